// An InvenSense MPU-9150 (MPU-6050 + AK8975 magnetometer) or MPU-6050 on a register bus
// (/dev/i2c-N through LinuxI2cBus, or Mpu9150Emulator), read by polling its FIFO as the Linux
// inv_mpu6050 driver reads it, without the data-ready interrupt.
//   Init: WHO_AM_I, PWR_MGMT_1 DEVICE_RESET, wake on the gyro-X PLL, CONFIG (DLPF), SMPLRT_DIV,
//   GYRO_CONFIG, ACCEL_CONFIG, FIFO_EN, USER_CTRL FIFO reset + enable; the AK8975 through the
//   INT_PIN_CFG I2C_BYPASS_EN bypass: WIA, its fuse ROM's ASA sensitivity adjustments, then
//   single measurements, one in flight at a time.
//   Read(): whole FIFO records only (a FIFO_COUNT that is not a multiple of the record is
//   counted); FIFO_OFLOW_INT (or a FIFO within 3 records of full, Linux's margin) resets the FIFO
//   and restarts the sample clock: nothing is returned across the lost data.
// Register names are the MPU-6000/6050 Register Map rev 4.2's and the AK8975 datasheet's.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/rig/measurements.h"
#include "hw/i2c/i2c_bus.h"

namespace panoptes::hw {

namespace mpu9150 {
// MPU-6050 registers.
constexpr uint8_t kSmplrtDiv = 0x19, kConfig = 0x1A, kGyroConfig = 0x1B, kAccelConfig = 0x1C, kFifoEn = 0x23,
                  kIntPinCfg = 0x37, kIntStatus = 0x3A, kAccelXoutH = 0x3B, kGyroZoutL = 0x48, kUserCtrl = 0x6A,
                  kPwrMgmt1 = 0x6B, kFifoCountH = 0x72, kFifoCountL = 0x73, kFifoRw = 0x74, kWhoAmI = 0x75;
constexpr uint8_t kWhoAmIValue = 0x68;
constexpr uint8_t kDeviceReset = 0x80, kSleep = 0x40, kClkselPllGyroX = 0x01;          // PWR_MGMT_1
constexpr uint8_t kTempFifoEn = 0x80, kGyroXyzFifoEn = 0x70, kAccelFifoEn = 0x08;        // FIFO_EN
constexpr uint8_t kI2cBypassEn = 0x02;                                                   // INT_PIN_CFG
constexpr uint8_t kFifoOflowInt = 0x10, kDataRdyInt = 0x01;                              // INT_STATUS
constexpr uint8_t kUserFifoEn = 0x40, kI2cMstEn = 0x20, kFifoReset = 0x04;               // USER_CTRL
constexpr int kFifoSize = 1024;
// GYRO_CONFIG / ACCEL_CONFIG FS_SEL, AFS_SEL (bits 4:3) and CONFIG DLPF_CFG (bits 2:0) tables.
constexpr int kGyroFsDps[4] = {250, 500, 1000, 2000};
constexpr double kGyroLsbPerDps[4] = {131, 65.5, 32.8, 16.4};
constexpr int kAccelFsG[4] = {2, 4, 8, 16};
constexpr double kAccelLsbPerG[4] = {16384, 8192, 4096, 2048};
constexpr int kDlpfGyroHz[7] = {256, 188, 98, 42, 20, 10, 5};  // DLPF_CFG 0 (off: 8 kHz gyro rate) .. 6
constexpr double kStandardGravity = 9.80665;
// Index of v in a table, -1 if absent.
template <class T, size_t N>
constexpr int IndexOf(const T (&table)[N], T v) {
  for (size_t i = 0; i < N; ++i)
    if (table[i] == v) return int(i);
  return -1;
}
// AK8975 registers (on the host's bus at 0x0C while the MPU's bypass is on).
constexpr uint8_t kAkAddress = 0x0C, kAkWia = 0x00, kAkSt1 = 0x02, kAkHxl = 0x03, kAkSt2 = 0x09, kAkCntl = 0x0A,
                  kAkAsax = 0x10;
constexpr uint8_t kAkWiaValue = 0x48, kAkDrdy = 0x01, kAkDerr = 0x04, kAkHofl = 0x08;  // ST1, ST2 bits
constexpr uint8_t kAkPowerDown = 0x00, kAkSingle = 0x01, kAkFuseRom = 0x0F;             // CNTL MODE
constexpr double kAkUtPerLsb = 0.3;
constexpr int kAkMax = 4095;  // 13-bit two's complement output
}  // namespace mpu9150

struct Mpu9150Options {
  uint8_t address = 0x68;         // 0x69 with AD0 high
  std::string sensor = "imu0";    // the rig file's name
  int sample_rate_hz = 200;       // 1 kHz (DLPF on) / (1 + SMPLRT_DIV): must divide 1000
  int dlpf_hz = 42;               // CONFIG DLPF_CFG: 188, 98, 42, 20, 10 or 5 (gyro bandwidth)
  int gyro_fs_dps = 500;          // 250, 500, 1000, 2000
  int accel_fs_g = 4;             // 2, 4, 8, 16
  bool magnetometer = true;       // the MPU-9150's AK8975; false for an MPU-6050
  bool fifo_temperature = false;  // TEMP_FIFO_EN: 14-byte records
  std::function<int64_t()> now_ns;          // host time, CLOCK_REALTIME ns (empty: the real one)
  std::function<void(int64_t)> sleep_ns;    // waits during init (empty: nanosleep)
  bool IsValid(std::string* why) const;
};

// A field sample in µT in the MPU's accel/gyro axes (the AK8975's x, y, z are the MPU's y, x, -z:
// the MPU-9150 product specification's axis figure; Linux's inv_mpu_magn_set_orient), with the
// fuse ROM's sensitivity adjustment applied. Stamped with the host time the single measurement
// was triggered.
struct MagReading {
  int64_t t_ns = 0;
  Eigen::Vector3d field_ut = Eigen::Vector3d::Zero();
  bool overflow = false;  // ST2 HOFL: |X|+|Y|+|Z| beyond the sensor's range, the values are not right
};

struct Mpu9150Reading {
  std::vector<rig::ImuSample> imu;
  std::vector<double> temperature_c;  // one per imu sample with fifo_temperature (TEMP_OUT/340 + 36.53)
  std::vector<MagReading> mag;        // at most one per Read()
};

struct Mpu9150Stats {
  int64_t samples = 0, overflows = 0, fifo_resets = 0, bad_counts = 0, mag_readings = 0, mag_errors = 0;
};

// Sample times for a FIFO polled without the data-ready interrupt. Linux stamps the newest record
// with the interrupt time and earlier ones a period apart; a poll has no such time (the newest
// record is up to a period old), so record k since the FIFO's reset is stamped t0 + k * P from
// what the last kWindow reads prove: records 0..m-1 were in the FIFO when its count was read
// (t0 + (m-1) P <= the host time after that read), record m was not (t0 + m P > the time before).
//   P  is the middle of the periods those bounds allow (those that leave t0 an interval), within
//      nominal +-4 % as inv_sensors_timestamp bounds its chip period (the part's clock
//      tolerance): nominal until the reads say otherwise; after a FIFO reset within what the
//      reads before it allowed (the chip's clock runs on);
//   t0 is the middle of its interval at that P. The oldest reads are dropped while the window
//      allows no period (the chip's clock drifted). A first read stamps its newest record half a
//      period before it; the intervals narrow as reads land near sample edges.
class FifoClock {
 public:
  static constexpr size_t kWindow = 256;
  explicit FifoClock(double nominal_period_ns);
  void Reset();
  // A count read between host times before_ns and after_ns saw records [0, m) since the reset;
  // `exact` false when the count was not whole records (record m may have been there too).
  void Observe(int64_t m, int64_t before_ns, int64_t after_ns, bool exact);
  int64_t Stamp(int64_t k) const { return ref_ns_ + int64_t(std::llround(t0_ + double(k) * period_)); }
  double period_ns() const { return period_; }

 private:
  struct Obs {
    int64_t m;
    double before, after;  // ns after ref_ns_
    bool exact;
  };
  double Width(double p, double* mid) const;
  double Widest(double a, double b) const;
  double Edge(double inside, double outside) const;
  double nominal_, period_;
  double prior_lo_, prior_hi_;      // the periods a window may take: nominal +-4 %, narrowed by reads before a reset
  double allowed_lo_, allowed_hi_;  // those the window allows now
  int64_t ref_ns_ = 0;
  double t0_ = 0;
  std::deque<Obs> obs_;
};

class Mpu9150 {
 public:
  // Initialises the chip (InputError naming the bus, address and register on any failure).
  // `bus` must outlive the driver.
  Mpu9150(I2cBus& bus, Mpu9150Options options);
  // Drains the FIFO (and takes the magnetometer's reading when it is ready). Call at least every
  // ~80 records' time (0.4 s at 200 Hz) or the FIFO overflows. A bus error propagates; the next
  // call first resets the FIFO (the failed transfer may have taken bytes).
  Mpu9150Reading Read();
  const Mpu9150Stats& stats() const { return stats_; }
  const FifoClock& clock() const { return clock_; }
  const std::array<uint8_t, 3>& asa() const { return asa_; }  // the AK8975 fuse ROM's ASAX/Y/Z
  int record_bytes() const { return record_; }

 private:
  void Reset();
  void Configure();
  void InitMagnetometer();
  void RestartFifo();
  void ReadFifo(Mpu9150Reading* out);
  void ReadMagnetometer(Mpu9150Reading* out);
  void TriggerMagnetometer();
  void Decode(const uint8_t* record, int64_t t_ns, Mpu9150Reading* out) const;
  std::string Where(uint8_t addr) const;  // "imu0 at 0x68"

  I2cBus& bus_;
  Mpu9150Options o_;
  int record_ = 12;
  FifoClock clock_;
  int64_t records_ = 0;  // read since the FIFO's last reset
  int64_t last_t_ns_ = 0;  // the last stamp given: stamps strictly increase
  bool needs_restart_ = false;
  std::array<uint8_t, 3> asa_{128, 128, 128};
  int64_t mag_trigger_ns_ = -1;  // -1: none in flight
  Mpu9150Stats stats_;
};

}  // namespace panoptes::hw
