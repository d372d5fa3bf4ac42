// A recorded or simulated dataset sequence served as live devices on their real protocols
// (`panoptes emulate`), for `panoptes record` to record through hw::OpenDevice:
//   cameras      one GvFakeCamera each on 127.0.0.<first_host_octet + k> (sensor name order),
//                serving the source frame at the emulated time (Mono8 / Mono16 PNGs);
//   lidar        a UdpReplay of its capture.pcap from the next address to the listener's ports;
//   rangefinder  a DimetixEmulator on a pty, the source reading nearest the emulated time;
//   IMU          `bus: emulated` in devices.yaml: the recorder runs the register-level emulator
//                on the sequence's data.csv (no process can share an emulated bus).
// One time map for everything: realtime = source time + offset_ns() (each sensor's data.csv
// times), the offset chosen at construction so that the sequence's first measurement comes
// `lead` from now; with speed != 1, realtime = start + (source - first) / speed.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/io/dataset.h"
#include "hw/devices.h"

namespace panoptes::hw {

class UdpReplay;

struct RigEmulatorOptions {
  double speed = 1;                   // 1: the recorded pace (cameras, rangefinder and lidar)
  double gvsp_lost_packet_ratio = 0;  // [0, 1]: every camera's GVSP packets dropped
  std::chrono::milliseconds lead{1500};  // before the first measurement (the recorder starts)
  int first_host_octet = 2;              // cameras at 127.0.0.2, .3, ...; the lidar after them
  std::string listener_address = "127.0.0.1";  // where the VLP-16's datagrams go
  uint16_t lidar_data_port = 2368, lidar_position_port = 8308;
  bool IsValid(std::string* why) const;
};

class RigEmulator {
 public:
  // Starts every device of the sequence (InputError naming the sensor it cannot serve).
  RigEmulator(const io::DatasetReader& dataset, std::string sequence, RigEmulatorOptions o = {});
  ~RigEmulator();  // Stop()
  RigEmulator(const RigEmulator&) = delete;
  RigEmulator& operator=(const RigEmulator&) = delete;

  // The addresses the cameras of `sequence` take: each must be held by an interface (lo).
  static std::vector<std::string> CameraAddresses(const io::DatasetReader& dataset, const std::string& sequence,
                                                  const RigEmulatorOptions& o);

  const Devices& devices() const { return devices_; }  // for devices.yaml
  int64_t offset_ns() const { return offset_ns_; }
  int64_t first_source_ns() const { return first_ns_; }
  int64_t end_realtime_ns() const { return ToRealtime(last_ns_); }  // the last measurement's
  int64_t ToRealtime(int64_t source_ns) const;
  int64_t ToSource(int64_t realtime_ns) const;
  // One line per device served: "<sensor>: <driver> <where> (<what>)".
  const std::vector<std::string>& served() const { return served_; }
  // Per camera: source frames its fake camera never showed (its timer woke a period late, on a
  // busy host, and the next tick showed the next frame). A recording lacks exactly these.
  std::map<std::string, int64_t> SkippedFrames() const;
  void Stop();  // every device, within ~100 ms; idempotent

 private:
  struct Camera;
  struct Range;
  void Bounds(const io::DatasetReader& dataset, const std::map<std::string, io::SensorYaml>& sensors);
  int64_t AlignedStart(const io::DatasetReader& dataset, const std::map<std::string, io::SensorYaml>& sensors, int64_t start) const;
  void StartCamera(const io::DatasetReader& dataset, const std::string& name, const io::SensorYaml& info, int octet);
  void StartLidar(const io::DatasetReader& dataset, const std::string& name, int octet);
  void StartRange(const io::DatasetReader& dataset, const std::string& name, const io::SensorYaml& info);
  void StartImu(const io::DatasetReader& dataset, const std::string& name, const io::SensorYaml& info);

  std::string sequence_;
  RigEmulatorOptions o_;
  int64_t first_ns_ = 0, last_ns_ = 0, start_realtime_ns_ = 0, offset_ns_ = 0;
  Devices devices_;
  std::vector<std::string> served_;
  std::vector<std::unique_ptr<Camera>> cameras_;
  std::vector<std::unique_ptr<Range>> ranges_;
  std::vector<std::unique_ptr<UdpReplay>> lidars_;
};

}  // namespace panoptes::hw
