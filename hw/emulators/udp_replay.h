// Replays a capture's UDP datagrams onto loopback at their recorded timing, as a device on the
// network would send them (tests and `panoptes emulate`; the VLP-16's data and position
// packets). Only datagrams to the mapped ports are sent, from `source_address` to
// `destination_address`, both of which must be loopback (127.0.0.0/8): the capture's own
// addresses (a sensor's 192.168.1.201 sending to 255.255.255.255) are never used. A network's
// faults on demand: datagrams dropped, duplicated, or swapped with the next one.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <string>
#include <thread>
#include <vector>

namespace panoptes::hw {

struct UdpReplayOptions {
  std::string pcap;
  std::string source_address = "127.0.0.2";       // the emulated device
  std::string destination_address = "127.0.0.1";  // the host's listener
  std::map<uint16_t, uint16_t> ports;  // capture's destination port -> port sent to
  double speed = 1;      // recorded timing / speed; 0: as fast as the socket takes them
  // A shared time map (`emulate`): record time t is due at CLOCK_REALTIME start_realtime_ns +
  // (t - start_record_ns) / speed; late datagrams go at once. 0: the first goes at once, the
  // rest relative to it.
  int64_t start_realtime_ns = 0, start_record_ns = 0;
  double drop = 0, duplicate = 0, reorder = 0;  // per-datagram probabilities
  uint64_t seed = 1;
};

class UdpReplay {
 public:
  // Reads the capture (InputError naming it), checks the addresses, starts sending.
  explicit UdpReplay(UdpReplayOptions options);
  ~UdpReplay();  // stops sending (within one datagram's wait)
  UdpReplay(const UdpReplay&) = delete;
  UdpReplay& operator=(const UdpReplay&) = delete;
  void Wait();  // until every datagram has been sent
  bool done() const { return done_; }
  int64_t sent() const { return sent_; }
  // The capture records dropped and duplicated (each counted once per copy sent).
  const std::vector<long>& dropped() const { return dropped_; }
  int64_t duplicated() const { return duplicated_; }
  // Why sending stopped early (a socket error), once done(); empty when every datagram went.
  std::string error() const { return done_ ? error_ : std::string(); }

 private:
  struct Item {
    long record;
    int64_t t_ns;
    uint16_t port;
    std::vector<uint8_t> payload;
  };
  void Run();
  UdpReplayOptions o_;
  std::vector<Item> items_;
  std::vector<long> dropped_;
  std::atomic<int64_t> sent_{0};
  int64_t duplicated_ = 0;
  std::string error_;
  std::atomic<bool> stop_{false}, done_{false};
  std::thread thread_;
};

}  // namespace panoptes::hw
