// A register-oriented I2C bus: the two transfers a sensor driver needs (register write, burst
// register read), behind an interface so that a driver runs unchanged on /dev/i2c-N and against
// a register-level emulator in the tests. Every failure is an InputError naming the bus and the
// 7-bit device address (a NACK from an absent device and a failed transfer alike).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace panoptes::hw {

class I2cBus {
 public:
  virtual ~I2cBus() = default;
  // Writes data[0..n) to consecutive registers from `reg` (one START: address, reg, data...).
  virtual void Write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t n) = 0;
  // Reads n bytes from `reg` on (a write of reg, a repeated START, n reads); the device decides
  // whether its register pointer advances (a FIFO data register does not).
  virtual void Read(uint8_t addr, uint8_t reg, uint8_t* data, size_t n) = 0;
  virtual const std::string& name() const = 0;  // /dev/i2c-1, "mpu9150 emulator"

  void WriteByte(uint8_t addr, uint8_t reg, uint8_t value) { Write(addr, reg, &value, 1); }
  uint8_t ReadByte(uint8_t addr, uint8_t reg) {
    uint8_t v = 0;
    Read(addr, reg, &v, 1);
    return v;
  }
};

// "0x68" for messages.
std::string Hex8(unsigned value);

// /dev/i2c-N through i2c-dev: each transfer is one ioctl(I2C_RDWR) (a read is a write of the
// register and a read joined by a repeated START, as the MPU and AK8975 datasheets require).
class LinuxI2cBus : public I2cBus {
 public:
  explicit LinuxI2cBus(std::string path);  // opens it: InputError if it cannot
  ~LinuxI2cBus() override;
  LinuxI2cBus(const LinuxI2cBus&) = delete;
  LinuxI2cBus& operator=(const LinuxI2cBus&) = delete;
  void Write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t n) override;
  void Read(uint8_t addr, uint8_t reg, uint8_t* data, size_t n) override;
  const std::string& name() const override { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace panoptes::hw
