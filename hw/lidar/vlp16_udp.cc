#include "hw/lidar/vlp16_udp.h"

#include <arpa/inet.h>
#include <poll.h>

#include <array>

#include "core/common/error.h"

namespace panoptes::hw {

bool Vlp16UdpOptions::IsValid(std::string* why) const {
  in_addr a;
  if (device_address.empty()) return *why = "no device address (the sensor's IPv4 address)", false;
  if (::inet_pton(AF_INET, device_address.c_str(), &a) != 1) return *why = "device address '" + device_address + "' is not IPv4", false;
  if (::inet_pton(AF_INET, bind_address.c_str(), &a) != 1) return *why = "bind address '" + bind_address + "' is not IPv4", false;
  if (position && position_port == data_port && data_port != 0) return *why = "the data and position ports are the same", false;
  if (assembler.cut_azimuth_deg < 0 || assembler.cut_azimuth_deg >= 360) return *why = "cut azimuth is outside 0..360 deg", false;
  return true;
}

namespace {
const Vlp16UdpOptions& Checked(const Vlp16UdpOptions& o) {
  std::string why;
  PANOPTES_INPUT_CHECK(o.IsValid(&why), "vlp16 " + o.bind_address + ":" + std::to_string(o.data_port), why);
  return o;
}
}  // namespace

Vlp16Udp::Vlp16Udp(Vlp16UdpOptions options)
    : o_(Checked(options)),
      device_(ParseIpv4(o_.device_address, "vlp16 device address")),
      data_(o_.bind_address, o_.data_port, true, o_.receive_buffer_bytes),
      assembler_(o_.assembler) {
  if (o_.position) position_ = std::make_unique<UdpSocket>(o_.bind_address, o_.position_port, true);
}

void Vlp16Udp::Drain() {
  std::array<uint8_t, 2048> buffer;
  UdpSocket::Datagram d;
  std::vector<rig::LidarScan> done;
  // At most 1024 datagrams a call: a flood cannot keep the caller from its deadline (or a stop).
  for (int n = 0; n < 1024 && data_.Receive(buffer.data(), buffer.size(), d); ++n) {
    if (d.sender.s_addr != device_.s_addr) {
      ++stats_.other_senders;
      continue;
    }
    ++stats_.datagrams;
    if (d.truncated) ++stats_.oversized;
    // d.size is the datagram's full length: one beyond the buffer is foreign by its length.
    assembler_.Feed(buffer.data(), d.size, d.receive_ns, done);
  }
  for (int n = 0; n < 1024 && position_ && position_->Receive(buffer.data(), buffer.size(), d); ++n) {
    if (d.sender.s_addr != device_.s_addr) {
      ++stats_.other_senders;
      continue;
    }
    const auto p = d.truncated ? std::nullopt : io::DecodeVlp16Position(buffer.data(), d.size);
    if (!p) {
      ++stats_.bad_positions;
      continue;
    }
    ++stats_.positions;
    stats_.pps_status = p->pps_status;
    stats_.nmea = p->nmea;
    stats_.gprmc_utc_ns = p->gprmc_utc_ns;
  }
  for (auto& s : done) ready_.push_back(std::move(s));
}

std::optional<rig::LidarScan> Vlp16Udp::NextScan(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    Drain();
    if (!ready_.empty()) {
      rig::LidarScan s = std::move(ready_.front());
      ready_.pop_front();
      return s;
    }
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count();
    if (left <= 0) return std::nullopt;
    pollfd fds[2] = {{data_.fd(), POLLIN, 0}, {position_ ? position_->fd() : -1, POLLIN, 0}};
    ::poll(fds, 2, int(std::min<long>(left, 100)));
  }
}

std::vector<rig::LidarScan> Vlp16Udp::Finish() {
  Drain();
  std::vector<rig::LidarScan> out(std::make_move_iterator(ready_.begin()), std::make_move_iterator(ready_.end()));
  ready_.clear();
  assembler_.Finish(out);
  return out;
}

}  // namespace panoptes::hw
