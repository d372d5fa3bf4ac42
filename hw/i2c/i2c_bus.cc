#include "hw/i2c/i2c_bus.h"

#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <linux/i2c.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <vector>

#include "core/common/error.h"

namespace panoptes::hw {

std::string Hex8(unsigned value) {
  char s[8];
  std::snprintf(s, sizeof s, "0x%02x", value & 0xFFu);
  return s;
}

LinuxI2cBus::LinuxI2cBus(std::string path) : path_(std::move(path)) {
  fd_ = ::open(path_.c_str(), O_RDWR | O_CLOEXEC);
  PANOPTES_INPUT_CHECK(fd_ >= 0, path_, "cannot open: " << std::strerror(errno));
}

LinuxI2cBus::~LinuxI2cBus() { ::close(fd_); }

void LinuxI2cBus::Write(uint8_t addr, uint8_t reg, const uint8_t* data, size_t n) {
  PANOPTES_INPUT_CHECK(n < 0xFFFF, path_, "address " << Hex8(addr) << ": a write of " << n << " bytes is too long");
  std::vector<uint8_t> buf(n + 1);
  buf[0] = reg;
  if (n > 0) std::memcpy(buf.data() + 1, data, n);
  i2c_msg msg{addr, 0, uint16_t(buf.size()), buf.data()};
  i2c_rdwr_ioctl_data xfer{&msg, 1};
  PANOPTES_INPUT_CHECK(::ioctl(fd_, I2C_RDWR, &xfer) >= 0, path_,
                       "address " << Hex8(addr) << ": write of register " << Hex8(reg) << " failed: " << std::strerror(errno));
}

void LinuxI2cBus::Read(uint8_t addr, uint8_t reg, uint8_t* data, size_t n) {
  PANOPTES_INPUT_CHECK(n > 0 && n <= 0xFFFF, path_, "address " << Hex8(addr) << ": a read of " << n << " bytes");
  i2c_msg msgs[2] = {{addr, 0, 1, &reg}, {addr, I2C_M_RD, uint16_t(n), data}};
  i2c_rdwr_ioctl_data xfer{msgs, 2};
  PANOPTES_INPUT_CHECK(::ioctl(fd_, I2C_RDWR, &xfer) >= 0, path_,
                       "address " << Hex8(addr) << ": read of " << n << " bytes from register " << Hex8(reg)
                                  << " failed: " << std::strerror(errno));
}

}  // namespace panoptes::hw
