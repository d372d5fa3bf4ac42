#include "hw/emulators/mpu9150_emulator.h"

#include <algorithm>
#include <cmath>

#include "core/common/error.h"
#include "hw/imu/mpu9150.h"
#include "core/common/units.h"

namespace panoptes::hw {
namespace {

using namespace mpu9150;

constexpr uint8_t kMpuAddress = 0x68;

int16_t Quantise(double v, int limit_lo = -32768, int limit_hi = 32767) {
  return int16_t(std::clamp<double>(std::nearbyint(v), limit_lo, limit_hi));
}

}  // namespace

Mpu9150Emulator::Mpu9150Emulator(Mpu9150EmulatorOptions options) : o_(std::move(options)) {
  PANOPTES_CHECK(o_.now_ns);
  PowerOnReset();
  ak_[kAkWia] = kAkWiaValue;
}

// Register reset values (register map section 3): all 0 but PWR_MGMT_1 (0x40: SLEEP) and
// WHO_AM_I; the FIFO empty.
void Mpu9150Emulator::PowerOnReset() {
  mpu_.fill(0);
  mpu_[kPwrMgmt1] = kSleep;
  mpu_[kWhoAmI] = o_.who_am_i;
  fifo_.clear();
  records_.clear();
  head_taken_ = 0;
}

[[noreturn]] void Mpu9150Emulator::Nack(uint8_t addr) const {
  throw InputError(name_, "address " + Hex8(addr) + ": no acknowledge (Remote I/O error)");
}

bool Mpu9150Emulator::AkReachable() const {
  return o_.magnetometer && (mpu_[kIntPinCfg] & kI2cBypassEn) && !(mpu_[kUserCtrl] & kI2cMstEn);
}

void Mpu9150Emulator::Write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t n) {
  const int64_t now = o_.now_ns();
  const bool mpu = addr == kMpuAddress;
  if (!mpu && !(addr == kAkAddress && AkReachable())) Nack(addr);
  Advance(now);
  if (mpu && now < reset_done_ns_) return;  // still in DEVICE_RESET
  for (size_t i = 0; i < n; ++i) mpu ? WriteMpu(uint8_t(reg + i), data[i], now) : WriteAk(uint8_t(reg + i), data[i], now);
}

void Mpu9150Emulator::Read(uint8_t addr, uint8_t reg, uint8_t* data, size_t n) {
  const int64_t now = o_.now_ns();
  const bool mpu = addr == kMpuAddress;
  if (!mpu && !(addr == kAkAddress && AkReachable())) Nack(addr);
  Advance(now);
  if (fail_left_ > 0 && addr == fail_addr_ && reg == fail_reg_) {
    --fail_left_;
    if (mpu && reg == kFifoRw)
      for (size_t i = 0; i < n / 2; ++i) PopFifo();
    throw InputError(name_, "address " + Hex8(addr) + ": read of register " + Hex8(reg) + " failed: Remote I/O error");
  }
  for (size_t i = 0; i < n; ++i) {
    // The pointer stays on FIFO_R_W (a burst of any length, 255 bytes and more); elsewhere it
    // increments through the register file.
    const size_t at = reg + i;
    const uint8_t r = mpu && reg <= kFifoRw && at > kFifoRw ? kFifoRw : uint8_t(at);
    data[i] = mpu ? ReadMpu(r, i == 0) : ReadAk(r);
  }
}

// The sample clock restarts on wake and on a rate change: 1 kHz with the DLPF on (DLPF_CFG
// 1..6), 8 kHz off, divided by 1 + SMPLRT_DIV.
void Mpu9150Emulator::Retime(int64_t now) {
  const int dlpf = mpu_[kConfig] & 7;
  const double rate_hz = (dlpf == 0 || dlpf == 7) ? 8000 : 1000;
  period_ns_ = 1e9 * (1 + mpu_[kSmplrtDiv]) / rate_hz / (1 + o_.clock_error);
  anchor_ns_ = now + o_.phase_ns % std::max<int64_t>(1, std::llround(period_ns_));
  k_ = 0;
}

void Mpu9150Emulator::Advance(int64_t now) {
  now_ = now;
  if (ak_ready_ns_ >= 0 && now >= ak_ready_ns_) {  // the single measurement is done
    for (int i = 0; i < 3; ++i) ak_[kAkHxl + 2 * i] = uint8_t(ak_raw_[i] & 0xFF), ak_[kAkHxl + 2 * i + 1] = uint8_t(uint16_t(ak_raw_[i]) >> 8);
    ak_[kAkSt2] = ak_st2_;
    ak_[kAkSt1] |= kAkDrdy;
    ak_[kAkCntl] = kAkPowerDown;  // single mode returns to power-down by itself
    ak_ready_ns_ = -1;
  }
  if (now < reset_done_ns_ || (mpu_[kPwrMgmt1] & kSleep)) return;
  auto at = [&](int64_t k) { return anchor_ns_ + std::llround(double(k) * period_ns_); };
  const int64_t due = int64_t(std::floor(double(now - anchor_ns_) / period_ns_));
  if (due - k_ > 200) k_ = due - 100;  // far behind: the skipped samples would be overwritten anyway
  for (; at(k_) <= now; ++k_) Sample(at(k_));
}

void Mpu9150Emulator::Sample(int64_t t) {
  const std::optional<rig::ImuSample> truth = o_.truth ? o_.truth(t) : rig::ImuSample{};
  if (!truth) return;
  const rig::ImuSample& s = *truth;
  const int gs = (mpu_[kGyroConfig] >> 3) & 3, as = (mpu_[kAccelConfig] >> 3) & 3;
  int16_t raw[7];  // ACCEL_XOUT .. GYRO_ZOUT, in register order
  for (int i = 0; i < 3; ++i) {
    raw[i] = Quantise(s.accel[i] / kStandardGravity * kAccelLsbPerG[as]);
    raw[4 + i] = Quantise(s.gyro[i] / kDeg * kGyroLsbPerDps[gs]);
  }
  raw[3] = Quantise((o_.temperature_c - 36.53) * 340);
  for (int i = 0; i < 7; ++i) mpu_[kAccelXoutH + 2 * i] = uint8_t(uint16_t(raw[i]) >> 8), mpu_[kAccelXoutH + 2 * i + 1] = uint8_t(raw[i] & 0xFF);
  mpu_[kIntStatus] |= kDataRdyInt;
  const uint8_t en = mpu_[kFifoEn];
  if (!(mpu_[kUserCtrl] & kUserFifoEn)) return;
  std::vector<uint8_t> rec;  // FIFO_EN's sensors in register order
  auto add = [&](uint8_t bit, int first, int bytes) {
    if (en & bit) rec.insert(rec.end(), mpu_.begin() + first, mpu_.begin() + first + bytes);
  };
  add(kAccelFifoEn, kAccelXoutH, 6), add(kTempFifoEn, kAccelXoutH + 6, 2);
  add(0x40, kAccelXoutH + 8, 2), add(0x20, kAccelXoutH + 10, 2), add(0x10, kAccelXoutH + 12, 2);  // XG, YG, ZG
  if (!rec.empty()) PushFifo(rec, t);
}

void Mpu9150Emulator::PushFifo(const std::vector<uint8_t>& bytes, int64_t t) {
  records_.push_back({t, int(bytes.size())});
  bool dropped = false;
  for (uint8_t b : bytes) {
    if (fifo_.size() == size_t(kFifoSize)) {  // full: the oldest byte is lost
      fifo_.pop_front();
      records_.front().intact = false;
      if (++head_taken_ == records_.front().bytes) records_.pop_front(), head_taken_ = 0;
      dropped = true;
    }
    fifo_.push_back(b);
  }
  if (dropped) mpu_[kIntStatus] |= kFifoOflowInt, ++overflows_;
}

// Reading an empty FIFO returns the last byte read again.
uint8_t Mpu9150Emulator::PopFifo() {
  if (fifo_.empty()) return last_fifo_byte_;
  last_fifo_byte_ = fifo_.front();
  fifo_.pop_front();
  if (++head_taken_ == records_.front().bytes) {
    if (records_.front().intact) read_times_.push_back(records_.front().t_ns);
    records_.pop_front(), head_taken_ = 0;
  }
  return last_fifo_byte_;
}

uint16_t Mpu9150Emulator::Count() {
  int c = int(fifo_.size());
  if (o_.glitch_count_every > 0 && ++count_reads_ % o_.glitch_count_every == 0) {
    const bool more = (count_reads_ / o_.glitch_count_every) % 2 == 1;  // alternately 5 bytes more / fewer
    c = more ? std::min(c + 5, kFifoSize) : std::max(c - 5, 0);
  }
  return uint16_t(c);
}

uint8_t Mpu9150Emulator::ReadMpu(uint8_t r, bool first) {
  switch (r) {
    case kFifoCountH: latched_count_ = Count(); return uint8_t(latched_count_ >> 8);
    case kFifoCountL: if (first) latched_count_ = Count(); return uint8_t(latched_count_ & 0xFF);
    case kFifoRw: return PopFifo();
    case kIntStatus: { const uint8_t v = mpu_[r]; mpu_[r] = 0; return v; }  // cleared by the read
    case kPwrMgmt1: return uint8_t(mpu_[r] | (now_ < reset_done_ns_ ? kDeviceReset : 0));
    default: return mpu_[r & 0x7F];
  }
}

void Mpu9150Emulator::WriteMpu(uint8_t r, uint8_t v, int64_t now) {
  switch (r) {
    case kPwrMgmt1:
      if (v & kDeviceReset) {
        PowerOnReset();
        reset_done_ns_ = now + o_.reset_ns;
        return;
      }
      if ((mpu_[r] & kSleep) && !(v & kSleep)) mpu_[r] = v, Retime(now);
      mpu_[r] = v;
      return;
    case kUserCtrl:  // FIFO_RESET acts while FIFO_EN is 0; the reset bits clear themselves
      if ((v & kFifoReset) && !(v & kUserFifoEn)) fifo_.clear(), records_.clear(), head_taken_ = 0;
      mpu_[r] = uint8_t(v & ~0x07);
      return;
    case kSmplrtDiv: case kConfig: mpu_[r] = v, Retime(now); return;
    case kIntStatus: case kFifoCountH: case kFifoCountL: case kFifoRw: case kWhoAmI: return;  // read-only here
    default: mpu_[r & 0x7F] = v;
  }
}

// CNTL MODE: single measurement (ready after the conversion), fuse ROM access, power-down.
void Mpu9150Emulator::WriteAk(uint8_t r, uint8_t v, int64_t now) {
  if (r != kAkCntl) return;  // the rest is read-only (ASTC, self-test, is not modelled)
  ak_[kAkCntl] = v & 0x0F;
  if (ak_[kAkCntl] == kAkSingle) Measure(now);
}

// The field in the AK8975's axes (the MPU's y, x, -z), divided by the sensitivity adjustment the
// driver multiplies by, 0.3 uT per LSB, 13 bits; ST2 HOFL at |X|+|Y|+|Z| >= 2400 uT.
void Mpu9150Emulator::Measure(int64_t t) {
  const Eigen::Vector3d f = o_.field_ut ? o_.field_ut(t) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d ak(f.y(), f.x(), -f.z());
  for (int i = 0; i < 3; ++i)
    ak_raw_[i] = Quantise(ak[i] / (kAkUtPerLsb * ((o_.asa[i] - 128) * 0.5 / 128 + 1)), -kAkMax - 1, kAkMax);
  ak_st2_ = ak.cwiseAbs().sum() >= 2400 ? kAkHofl : 0;
  ak_ready_ns_ = t + o_.mag_conversion_ns;
}

uint8_t Mpu9150Emulator::ReadAk(uint8_t r) {
  r &= 0x1F;
  if (r >= kAkAsax && r < kAkAsax + 3) return ak_[kAkCntl] == kAkFuseRom ? o_.asa[r - kAkAsax] : 0;
  if (r >= kAkHxl && r <= kAkSt2) ak_[kAkSt1] &= uint8_t(~kAkDrdy);  // reading the data or ST2 clears DRDY
  return ak_[r];
}

}  // namespace panoptes::hw
