#include "hw/emulators/udp_replay.h"

#include <chrono>
#include <random>

#include "core/common/error.h"
#include "core/io/pcap.h"
#include "hw/net/udp_socket.h"

namespace panoptes::hw {

UdpReplay::UdpReplay(UdpReplayOptions options) : o_(std::move(options)) {
  for (const auto* a : {&o_.source_address, &o_.destination_address})
    PANOPTES_INPUT_CHECK(IsLoopback(ParseIpv4(*a, "udp replay")), "udp replay", "address " << *a << " is not loopback (127.0.0.0/8): an emulator sends nowhere else");
  PANOPTES_INPUT_CHECK(o_.speed >= 0, "udp replay", "speed " << o_.speed << " is negative");
  io::PcapUdpReader reader(o_.pcap);
  while (auto d = reader.Next()) {
    const auto port = o_.ports.find(d->dst_port);
    if (port != o_.ports.end()) items_.push_back({d->record, d->t_ns, port->second, std::move(d->payload)});
  }
  // Decided up front, so the caller can know what was dropped before the replay ends.
  std::mt19937_64 g(o_.seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Item> faulty;
  for (size_t i = 0; i < items_.size(); ++i) {
    if (u(g) < o_.drop) {
      dropped_.push_back(items_[i].record);
      continue;
    }
    if (u(g) < o_.reorder && i + 1 < items_.size()) {  // the next one first
      std::swap(items_[i], items_[i + 1]);
      std::swap(items_[i].t_ns, items_[i + 1].t_ns);  // sent at the recorded times, in swapped order
    }
    faulty.push_back(items_[i]);
    if (u(g) < o_.duplicate) faulty.push_back(items_[i]), ++duplicated_;
  }
  items_ = std::move(faulty);
  thread_ = std::thread([this] { Run(); });
}

UdpReplay::~UdpReplay() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void UdpReplay::Wait() {
  if (thread_.joinable()) thread_.join();
}

void UdpReplay::Run() {
  try {
    UdpSocket socket(o_.source_address, 0);
    const in_addr to = ParseIpv4(o_.destination_address, "udp replay");
    // The time map's origin on the steady clock (sleeps never jump with the realtime clock).
    auto start = std::chrono::steady_clock::now();
    int64_t origin = items_.empty() ? 0 : items_.front().t_ns;
    if (o_.start_realtime_ns != 0) {
      const int64_t now_rt = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
      start += std::chrono::nanoseconds(o_.start_realtime_ns - now_rt);
      origin = o_.start_record_ns;
    }
    for (const Item& item : items_) {
      if (o_.speed > 0) {
        const auto due = start + std::chrono::nanoseconds(int64_t(double(item.t_ns - origin) / o_.speed));
        while (!stop_ && std::chrono::steady_clock::now() < due)
          std::this_thread::sleep_for(std::min<std::chrono::nanoseconds>(due - std::chrono::steady_clock::now(), std::chrono::milliseconds(20)));
      }
      if (stop_) break;
      socket.SendTo(item.payload.data(), item.payload.size(), to, item.port);
      ++sent_;
    }
  } catch (const std::exception& e) {  // never through the thread
    error_ = e.what();
  }
  done_ = true;
}

}  // namespace panoptes::hw
