// An MPU-9150 at register level behind the I2cBus interface (no kernel i2c device is needed):
// the MPU-6050's register file at 0x68 and the AK8975's at 0x0C, the latter answering only while
// INT_PIN_CFG I2C_BYPASS_EN is set (and USER_CTRL I2C_MST_EN clear), as on the part.
// Time is virtual: every transfer first brings the chip up to now_ns(), the clock the test also
// gives the driver, so tests are deterministic and never sleep. Samples come at 1 kHz (8 kHz with
// the DLPF off) / (1 + SMPLRT_DIV) on the chip's own clock (clock_error off nominal), from
// truth(t) quantised to GYRO_CONFIG / ACCEL_CONFIG's LSBs and clipped to int16, into a 1024-byte
// FIFO. On overflow the oldest bytes are overwritten and FIFO_OFLOW_INT set (the register map's
// FIFO_R_W description: "the oldest data will be lost and new data will be written"), so records
// lose their alignment until USER_CTRL FIFO_RESET. It misbehaves on request: a wrong WHO_AM_I,
// FIFO counts that are not whole records, reads that fail as an I/O error would.
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/rig/measurements.h"
#include "hw/i2c/i2c_bus.h"

namespace panoptes::hw {

struct Mpu9150EmulatorOptions {
  std::function<int64_t()> now_ns;                        // virtual time (required)
  // Rate (rad/s) and specific force (m/s^2) at t; none: the chip takes no sample then (an
  // emulated record's time outside the record: no FIFO record, DATA_RDY not raised).
  std::function<std::optional<rig::ImuSample>(int64_t t_ns)> truth;
  std::function<Eigen::Vector3d(int64_t t_ns)> field_ut;  // in the MPU's axes (empty: 0)
  double clock_error = 0;          // the chip's sample clock runs (1 + clock_error) x nominal
  int64_t phase_ns = 1'234'567;    // first sample this long (mod a period) after wake / rate change
  double temperature_c = 25;
  bool magnetometer = true;        // false: an MPU-6050, nothing answers at 0x0C
  std::array<uint8_t, 3> asa = {128, 128, 128};  // the AK8975 fuse ROM's ASAX/Y/Z
  uint8_t who_am_i = 0x68;
  int glitch_count_every = 0;      // every k-th FIFO_COUNT read reports 5 bytes more (0: never)
  int64_t reset_ns = 50'000'000;   // DEVICE_RESET: writes ignored until done
  int64_t mag_conversion_ns = 7'300'000;  // AK8975 single measurement (typ 7.3, max 9 ms)
};

class Mpu9150Emulator : public I2cBus {
 public:
  explicit Mpu9150Emulator(Mpu9150EmulatorOptions options);
  void Write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t n) override;
  void Read(uint8_t addr, uint8_t reg, uint8_t* data, size_t n) override;
  const std::string& name() const override { return name_; }

  uint8_t reg(uint8_t r) const { return mpu_[r & 0x7F]; }
  uint8_t ak_reg(uint8_t r) const { return ak_[r & 0x1F]; }
  double period_ns() const { return period_ns_; }  // the true sample period
  int fifo_bytes() const { return int(fifo_.size()); }
  int64_t overflows() const { return overflows_; }
  // The true sample time of every record read out of the FIFO whole, in order.
  const std::vector<int64_t>& read_times() const { return read_times_; }
  // The AK8975's raw output (its own axes) of the last single measurement.
  const std::array<int16_t, 3>& ak_raw() const { return ak_raw_; }
  // The next n reads starting at `reg` of `addr` throw as an I/O error; a FIFO_R_W read takes
  // half its bytes first (a transfer cut short).
  void FailReads(uint8_t addr, uint8_t reg, int n) { fail_addr_ = addr, fail_reg_ = reg, fail_left_ = n; }

 private:
  struct Record {
    int64_t t_ns;
    int bytes;
    bool intact = true;
  };
  void PowerOnReset();
  void Advance(int64_t now);
  void Sample(int64_t t);
  void PushFifo(const std::vector<uint8_t>& bytes, int64_t t);
  uint8_t PopFifo();
  void Retime(int64_t now);
  void WriteMpu(uint8_t r, uint8_t v, int64_t now);
  uint8_t ReadMpu(uint8_t r, bool first);
  uint16_t Count();  // FIFO_COUNT as read, glitches included
  void WriteAk(uint8_t r, uint8_t v, int64_t now);
  uint8_t ReadAk(uint8_t r);
  void Measure(int64_t t);
  bool AkReachable() const;
  [[noreturn]] void Nack(uint8_t addr) const;

  Mpu9150EmulatorOptions o_;
  std::string name_ = "mpu9150 emulator";
  std::array<uint8_t, 128> mpu_{};
  std::array<uint8_t, 32> ak_{};
  int64_t now_ = 0, reset_done_ns_ = 0;
  int64_t anchor_ns_ = 0, k_ = 0;  // sample k at anchor + k * period
  double period_ns_ = 5e6;
  std::deque<uint8_t> fifo_;
  std::deque<Record> records_;
  int head_taken_ = 0;  // bytes of records_.front() already read or dropped
  uint8_t last_fifo_byte_ = 0;
  uint16_t latched_count_ = 0;
  int64_t count_reads_ = 0, overflows_ = 0;
  std::vector<int64_t> read_times_;
  int64_t ak_ready_ns_ = -1;
  std::array<int16_t, 3> ak_raw_{};
  uint8_t ak_st2_ = 0;
  uint8_t fail_addr_ = 0, fail_reg_ = 0;
  int fail_left_ = 0;
};

}  // namespace panoptes::hw
