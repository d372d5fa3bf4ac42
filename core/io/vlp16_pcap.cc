#include "core/io/vlp16_pcap.h"

#include "core/common/error.h"
#include "core/io/pcap.h"

namespace panoptes::io {

void WriteVlp16Pcap(const std::string& path, const std::vector<rig::LidarScan>& scans, double rotation_hz,
                    rig::LidarReturnMode mode) {
  PcapUdpWriter w(path);
  UdpDatagram d;
  d.src_ip = {192, 168, 1, 201}, d.dst_ip = {255, 255, 255, 255};  // the sensor's factory setting; never sent
  d.src_port = d.dst_port = kVlp16DataPort;
  for (const auto& scan : scans) {
    const auto packets = EncodeVlp16Packets(scan, rotation_hz, mode);
    for (size_t i = 0; i < packets.size(); ++i) {
      d.t_ns = Vlp16PacketTimeNs(scan.t_ns, int(i), mode);
      d.payload.assign(packets[i].begin(), packets[i].end());
      w.Write(d);
    }
  }
  w.Close();
}

std::vector<rig::LidarScan> ReadVlp16Pcap(const std::string& path, const std::string& sensor, Vlp16Stats* stats) {
  PcapUdpReader reader(path);
  Vlp16AssemblerOptions o;
  o.sensor = sensor;
  Vlp16Assembler assembler(o);
  std::vector<rig::LidarScan> scans;
  while (auto d = reader.Next()) {
    if (d->dst_port != kVlp16DataPort || d->payload.size() != kVlp16PayloadBytes) continue;
    if (!assembler.Feed(d->payload.data(), d->payload.size(), d->t_ns, scans))
      throw InputError(path, "record " + std::to_string(d->record) + ": " + assembler.stats().last_foreign);
  }
  assembler.Finish(scans);
  if (stats) *stats = assembler.stats();
  return scans;
}

}  // namespace panoptes::io
