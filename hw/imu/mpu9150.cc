#include "hw/imu/mpu9150.h"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/common/error.h"
#include "core/common/units.h"

namespace panoptes::hw {
namespace {

using namespace mpu9150;

constexpr int64_t kMs = 1'000'000;
constexpr int64_t kResetWaitNs = 100 * kMs;   // PWR_MGMT_1 DEVICE_RESET: Linux's power-up wait
constexpr int64_t kGyroStartNs = 30 * kMs;    // gyro start-up before its PLL clocks the part
constexpr int64_t kAkModeWaitNs = kMs / 10;   // AK8975: 100 us between CNTL mode changes
constexpr int64_t kAkTimeoutNs = 50 * kMs;    // a single measurement takes at most 9 ms
constexpr double kPeriodBound = 0.04;         // +-4 %: the chip's clock tolerance
constexpr double kDriftBound = 1e-3;          // its drift between two FIFO resets: 10 x a crystal's over temperature (~100 ppm)

int64_t RealtimeNs() {
  timespec ts{};
  ::clock_gettime(CLOCK_REALTIME, &ts);
  return int64_t(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void SleepNs(int64_t ns) {
  timespec ts{time_t(ns / 1'000'000'000), long(ns % 1'000'000'000)};
  while (::nanosleep(&ts, &ts) != 0) {}
}

int16_t Be16(const uint8_t* p) { return int16_t(uint16_t(p[0]) << 8 | p[1]); }
int16_t Le16(const uint8_t* p) { return int16_t(uint16_t(p[1]) << 8 | p[0]); }
bool AtLimit(int16_t v) { return v == 32767 || v == -32768; }

}  // namespace

bool Mpu9150Options::IsValid(std::string* why) const {
  if (address != 0x68 && address != 0x69) return *why = "address must be 0x68 or 0x69 (AD0)", false;
  if (sensor.empty()) return *why = "no sensor name", false;
  if (sample_rate_hz < 4 || sample_rate_hz > 1000 || 1000 % sample_rate_hz != 0)
    return *why = "sample rate " + std::to_string(sample_rate_hz) + " Hz must divide 1000 (1 kHz / (1 + SMPLRT_DIV))", false;
  if (IndexOf(kDlpfGyroHz, dlpf_hz) < 1) return *why = "DLPF must be 188, 98, 42, 20, 10 or 5 Hz", false;
  if (IndexOf(kGyroFsDps, gyro_fs_dps) < 0) return *why = "gyro range must be 250, 500, 1000 or 2000 dps", false;
  if (IndexOf(kAccelFsG, accel_fs_g) < 0) return *why = "accel range must be 2, 4, 8 or 16 g", false;
  return true;
}

FifoClock::FifoClock(double nominal_period_ns)
    : nominal_(nominal_period_ns), period_(nominal_period_ns), prior_lo_(nominal_ * (1 - kPeriodBound)),
      prior_hi_(nominal_ * (1 + kPeriodBound)), allowed_lo_(prior_lo_), allowed_hi_(prior_hi_) {}

// The chip's clock runs on through a FIFO reset: the periods the reads before it allowed (widened
// by kDriftBound for the drift since) bound the period after it. Without them each epoch starts
// again from +-4 %, and the first reads after a reset, all a few records apart, leave the period
// one-sided there: the oldest records of a long first burst stamped up to a period off.
void FifoClock::Reset() {
  prior_lo_ = std::max(nominal_ * (1 - kPeriodBound), allowed_lo_ - kDriftBound * nominal_);
  prior_hi_ = std::min(nominal_ * (1 + kPeriodBound), allowed_hi_ + kDriftBound * nominal_);
  allowed_lo_ = prior_lo_, allowed_hi_ = prior_hi_;
  period_ = 0.5 * (prior_lo_ + prior_hi_);
  obs_.clear();
  t0_ = 0;
}

// The t0 interval the window allows for period p: [max lower, min upper]; its width (negative:
// the reads contradict each other at p) and its midpoint. A window without a whole-record count
// has no lower bound: t0 is then taken half a period below the upper one.
double FifoClock::Width(double p, double* mid) const {
  const double inf = std::numeric_limits<double>::infinity();
  double lo = -inf, hi = inf;
  for (const Obs& o : obs_) {
    if (o.m >= 1) hi = std::min(hi, o.after - double(o.m - 1) * p);  // record m-1 was there by `after`
    if (o.exact) lo = std::max(lo, o.before - double(o.m) * p);      // record m was not by `before`
  }
  if (std::isinf(lo)) lo = hi - p;
  if (mid) *mid = 0.5 * (lo + hi);
  return hi - lo;
}

// Width(p) is concave (a minimum of lines less a maximum of lines): a ternary search finds where
// it is widest, and bisection the ends of the periods it allows (Width >= 0).
double FifoClock::Widest(double a, double b) const {
  for (int i = 0; i < 50 && b - a > 0.01; ++i) {
    const double p1 = a + (b - a) / 3, p2 = b - (b - a) / 3;
    if (Width(p1, nullptr) < Width(p2, nullptr)) a = p1;
    else b = p2;
  }
  return 0.5 * (a + b);
}

double FifoClock::Edge(double inside, double outside) const {
  if (Width(outside, nullptr) >= 0) return outside;
  for (int i = 0; i < 40 && std::abs(outside - inside) > 0.01; ++i) {
    const double mid = 0.5 * (inside + outside);
    (Width(mid, nullptr) >= 0 ? inside : outside) = mid;
  }
  return inside;
}

void FifoClock::Observe(int64_t m, int64_t before_ns, int64_t after_ns, bool exact) {
  if (obs_.empty()) ref_ns_ = before_ns;
  obs_.push_back({m, double(before_ns - ref_ns_), double(after_ns - ref_ns_), exact});
  if (obs_.size() > kWindow) obs_.pop_front();
  if (obs_.back().m == 0) return;  // no record yet: nothing to stamp
  for (;;) {
    const double widest = Widest(prior_lo_, prior_hi_);
    if (Width(widest, nullptr) >= 0 || obs_.size() == 1) {
      allowed_lo_ = Edge(widest, prior_lo_), allowed_hi_ = Edge(widest, prior_hi_);
      period_ = 0.5 * (allowed_lo_ + allowed_hi_);
      Width(period_, &t0_);
      return;
    }
    // The window contradicts itself at every period: the period may have left what the reads
    // before a reset allowed (the prior widens to the part's tolerance first), or the chip's clock
    // drifted (the oldest read goes).
    const double lo = nominal_ * (1 - kPeriodBound), hi = nominal_ * (1 + kPeriodBound);
    if (prior_lo_ > lo || prior_hi_ < hi) prior_lo_ = lo, prior_hi_ = hi;
    else obs_.pop_front();
  }
}

Mpu9150::Mpu9150(I2cBus& bus, Mpu9150Options options)
    : bus_(bus), o_(std::move(options)), clock_(1e9 / std::max(1, o_.sample_rate_hz)) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), bus_.name(), o_.sensor << ": " << why);
  if (!o_.now_ns) o_.now_ns = RealtimeNs;
  if (!o_.sleep_ns) o_.sleep_ns = SleepNs;
  record_ = 12 + (o_.fifo_temperature ? 2 : 0);
  Reset();
  Configure();
  if (o_.magnetometer) InitMagnetometer();
  RestartFifo();
  stats_.fifo_resets = 0;  // the first is part of the set-up
}

std::string Mpu9150::Where(uint8_t addr) const { return o_.sensor + " at " + Hex8(addr); }

void Mpu9150::Reset() {
  const uint8_t who = bus_.ReadByte(o_.address, kWhoAmI);
  PANOPTES_INPUT_CHECK(who == kWhoAmIValue, bus_.name(),
                       Where(o_.address) << ": WHO_AM_I (0x75) reads " << Hex8(who) << ", expected 0x68 (an MPU-6050 / MPU-9150)");
  bus_.WriteByte(o_.address, kPwrMgmt1, kDeviceReset);
  o_.sleep_ns(kResetWaitNs);
  for (int i = 0; bus_.ReadByte(o_.address, kPwrMgmt1) & kDeviceReset; ++i) {  // the bit clears when done
    PANOPTES_INPUT_CHECK(i < 10, bus_.name(), Where(o_.address) << ": PWR_MGMT_1 DEVICE_RESET did not clear");
    o_.sleep_ns(10 * kMs);
  }
  bus_.WriteByte(o_.address, kPwrMgmt1, kClkselPllGyroX);  // SLEEP cleared, CLKSEL = 1
  o_.sleep_ns(kGyroStartNs);
}

void Mpu9150::Configure() {
  const uint8_t a = o_.address;
  bus_.WriteByte(a, kConfig, uint8_t(IndexOf(kDlpfGyroHz, o_.dlpf_hz)));       // EXT_SYNC_SET 0, DLPF_CFG
  bus_.WriteByte(a, kSmplrtDiv, uint8_t(1000 / o_.sample_rate_hz - 1));        // 1 kHz with the DLPF on
  bus_.WriteByte(a, kGyroConfig, uint8_t(IndexOf(kGyroFsDps, o_.gyro_fs_dps) << 3));
  bus_.WriteByte(a, kAccelConfig, uint8_t(IndexOf(kAccelFsG, o_.accel_fs_g) << 3));
  bus_.WriteByte(a, kFifoEn, uint8_t(kAccelFifoEn | kGyroXyzFifoEn | (o_.fifo_temperature ? kTempFifoEn : 0)));
  bus_.WriteByte(a, kIntPinCfg, o_.magnetometer ? kI2cBypassEn : 0);  // USER_CTRL I2C_MST_EN stays 0
}

void Mpu9150::InitMagnetometer() {
  const uint8_t wia = bus_.ReadByte(kAkAddress, kAkWia);
  PANOPTES_INPUT_CHECK(wia == kAkWiaValue, bus_.name(),
                       Where(kAkAddress) << ": AK8975 WIA (0x00) reads " << Hex8(wia) << ", expected 0x48");
  bus_.WriteByte(kAkAddress, kAkCntl, kAkFuseRom);
  o_.sleep_ns(kAkModeWaitNs);
  bus_.Read(kAkAddress, kAkAsax, asa_.data(), 3);
  bus_.WriteByte(kAkAddress, kAkCntl, kAkPowerDown);
  o_.sleep_ns(kAkModeWaitNs);
  TriggerMagnetometer();
}

// USER_CTRL: FIFO_RESET takes effect with FIFO_EN 0, then the FIFO is enabled again.
void Mpu9150::RestartFifo() {
  needs_restart_ = true;  // until it is done: a failed transfer here leaves the FIFO disabled or stale
  bus_.WriteByte(o_.address, kUserCtrl, kFifoReset);
  bus_.WriteByte(o_.address, kUserCtrl, kUserFifoEn);
  (void)bus_.ReadByte(o_.address, kIntStatus);  // clears a FIFO_OFLOW_INT from before the reset
  clock_.Reset();
  records_ = 0;
  needs_restart_ = false;
  ++stats_.fifo_resets;
}

Mpu9150Reading Mpu9150::Read() {
  Mpu9150Reading out;
  if (needs_restart_) RestartFifo();
  ReadFifo(&out);
  if (o_.magnetometer) ReadMagnetometer(&out);
  return out;
}

void Mpu9150::ReadFifo(Mpu9150Reading* out) {
  const uint8_t a = o_.address;
  const uint8_t status = bus_.ReadByte(a, kIntStatus);  // read-to-clear (INT_PIN_CFG INT_RD_CLEAR 0)
  if (status & kFifoOflowInt) {
    ++stats_.overflows;  // the oldest bytes were overwritten: records are no longer aligned
    RestartFifo();
    return;
  }
  // The count, bracketed by host times for the clock. A bracket wider than half a period (the host
  // was preempted in it) says little of when the count was latched, and right after a reset it is
  // all the clock knows: the count is read again, twice at most. Every read is an observation;
  // the last one's records are read.
  int n = 0;
  for (int attempt = 0;; ++attempt) {
    uint8_t c[2];
    const int64_t before = o_.now_ns();
    bus_.Read(a, kFifoCountH, c, 2);  // FIFO_COUNT_H, FIFO_COUNT_L: big-endian
    const int64_t after = o_.now_ns();
    const int count = c[0] << 8 | c[1];
    if (count > kFifoSize - 3 * record_) {
      ++stats_.overflows;  // full, or about to be while the burst runs
      RestartFifo();
      return;
    }
    const bool whole = count % record_ == 0;
    if (!whole) ++stats_.bad_counts;  // a record being written, or a glitch: whole records only
    n = count / record_;
    clock_.Observe(records_ + n, before, after, whole);
    if (double(after - before) <= 0.5 * clock_.period_ns() || attempt == 2) break;
  }
  if (n == 0) return;
  std::vector<uint8_t> buf(size_t(n * record_));
  const int chunk = (255 / record_) * record_;  // some adapters cap a message at 255 bytes
  needs_restart_ = true;  // until every byte counted is read: a failed transfer leaves the FIFO misaligned
  for (int off = 0; off < n * record_; off += chunk)
    bus_.Read(a, kFifoRw, buf.data() + off, size_t(std::min(chunk, n * record_ - off)));
  // An overflow since the status read above (the host stalled between the count and the burst, or
  // within it) overwrote the oldest bytes: the burst may have started inside a record, an
  // accelerometer's bytes with another record's. Nothing in it is trusted.
  if (bus_.ReadByte(a, kIntStatus) & kFifoOflowInt) {
    ++stats_.overflows;
    RestartFifo();
    return;
  }
  needs_restart_ = false;
  for (int i = 0; i < n; ++i) {
    last_t_ns_ = std::max(clock_.Stamp(records_ + i), last_t_ns_ + 1);  // never back as the estimate moves
    Decode(buf.data() + i * record_, last_t_ns_, out);
  }
  records_ += n;
  stats_.samples += n;
}

// A record: ACCEL_XOUT_H .. ACCEL_ZOUT_L, (TEMP_OUT_H/L), GYRO_XOUT_H .. GYRO_ZOUT_L, big-endian,
// in register order as FIFO_EN selects them.
void Mpu9150::Decode(const uint8_t* r, int64_t t_ns, Mpu9150Reading* out) const {
  const double accel_scale = kStandardGravity / kAccelLsbPerG[IndexOf(kAccelFsG, o_.accel_fs_g)];
  const double gyro_scale = kDeg / kGyroLsbPerDps[IndexOf(kGyroFsDps, o_.gyro_fs_dps)];
  const uint8_t* g = r + (o_.fifo_temperature ? 8 : 6);
  rig::ImuSample s;
  s.t_ns = t_ns;
  for (int i = 0; i < 3; ++i) {
    const int16_t ra = Be16(r + 2 * i), rg = Be16(g + 2 * i);
    s.accel[i] = ra * accel_scale;
    s.gyro[i] = rg * gyro_scale;
    s.saturated = s.saturated || AtLimit(ra) || AtLimit(rg);
  }
  out->imu.push_back(s);
  if (o_.fifo_temperature) out->temperature_c.push_back(Be16(r + 6) / 340.0 + 36.53);
}

void Mpu9150::TriggerMagnetometer() {
  mag_trigger_ns_ = o_.now_ns();
  bus_.WriteByte(kAkAddress, kAkCntl, kAkSingle);
}

// ST1 DRDY, then HXL .. HZH (little-endian) and ST2 in one burst; the next single measurement.
void Mpu9150::ReadMagnetometer(Mpu9150Reading* out) {
  if (!(bus_.ReadByte(kAkAddress, kAkSt1) & kAkDrdy)) {
    if (o_.now_ns() - mag_trigger_ns_ > kAkTimeoutNs) {  // no DRDY: ask again
      ++stats_.mag_errors;
      TriggerMagnetometer();
    }
    return;
  }
  uint8_t d[7];
  bus_.Read(kAkAddress, kAkHxl, d, 7);
  const int64_t t = mag_trigger_ns_;
  TriggerMagnetometer();
  if (d[6] & kAkDerr) {  // ST2 DERR: read while the data were being written
    ++stats_.mag_errors;
    return;
  }
  Eigen::Vector3d ak;
  for (int i = 0; i < 3; ++i) ak[i] = Le16(d + 2 * i) * kAkUtPerLsb * ((asa_[i] - 128) * 0.5 / 128 + 1);  // Hadj
  MagReading m;
  m.t_ns = t;
  m.field_ut = Eigen::Vector3d(ak.y(), ak.x(), -ak.z());
  m.overflow = (d[6] & kAkHofl) != 0;
  out->mag.push_back(m);
  ++stats_.mag_readings;
}

}  // namespace panoptes::hw
