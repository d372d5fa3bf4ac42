// VLP-16 PCAP captures (Ethernet / IPv4 / UDP to port 2368) through the packet codec and the
// revolution assembler of core/io/vlp16_packets.h, the same ones the live socket runs.
#pragma once

#include <string>
#include <vector>

#include "core/io/vlp16_packets.h"

namespace panoptes::io {

// A PCAP file of the scans' packets, each record stamped with its packet's time. Throws
// InputError(path) when it cannot be written.
void WriteVlp16Pcap(const std::string& path, const std::vector<rig::LidarScan>& scans, double rotation_hz,
                    rig::LidarReturnMode mode);
// Every VLP-16 data packet of a PCAP capture (microsecond or nanosecond, either byte order),
// assembled into revolutions (Vlp16Assembler: the hour from the record times, cut at 0 deg);
// other datagrams (ports, position packets, other lengths) are skipped. A datagram to port 2368
// of a data packet's length that is not one is an InputError naming the record. `stats` (if
// given) gets the assembler's counts and warnings (e.g. a product byte other than 0x22).
std::vector<rig::LidarScan> ReadVlp16Pcap(const std::string& path, const std::string& sensor = "lidar0",
                                          Vlp16Stats* stats = nullptr);

}  // namespace panoptes::io
