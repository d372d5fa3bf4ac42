// The thin seam between the V4L2 capture driver (camera/v4l2_camera.h) and the kernel: the four
// calls a memory-mapped V4L2 capture makes on a /dev/videoN file descriptor, as ioctl(2),
// mmap(2), munmap(2) and poll(2) would make them. LinuxV4l2Io is the real device node;
// emulators/v4l2_fake.h is an in-process fake of the kernel's state machine behind the same
// calls (tests).
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <string>

namespace panoptes::hw {

class V4l2Io {
 public:
  virtual ~V4l2Io() = default;
  // A VIDIOC_* request on its argument struct: 0, or -1 with errno set, like ioctl(2). The device
  // is non-blocking: VIDIOC_DQBUF with no filled buffer fails with EAGAIN.
  virtual int Ioctl(unsigned long request, void* arg) = 0;
  // A buffer's memory (PROT_READ | PROT_WRITE, MAP_SHARED) at the offset VIDIOC_QUERYBUF gave
  // (v4l2_buffer.m.offset): the address, or MAP_FAILED with errno set, like mmap(2).
  virtual void* Mmap(size_t length, off_t offset) = 0;
  virtual void Munmap(void* address, size_t length) = 0;
  // Waits up to timeout_ms for a filled buffer: > 0 readable (or an error condition the next
  // VIDIOC_DQBUF reports: POLLERR when not streaming, the device gone), 0 timeout, -1 errno.
  virtual int Poll(int timeout_ms) = 0;
};

// /dev/videoN opened O_RDWR | O_NONBLOCK | O_CLOEXEC (InputError naming the path if it cannot
// be); ioctl retried on EINTR, mmap on the descriptor, poll for POLLIN. Closed on destruction.
class LinuxV4l2Io : public V4l2Io {
 public:
  explicit LinuxV4l2Io(std::string path);
  ~LinuxV4l2Io() override;
  LinuxV4l2Io(const LinuxV4l2Io&) = delete;
  LinuxV4l2Io& operator=(const LinuxV4l2Io&) = delete;
  int Ioctl(unsigned long request, void* arg) override;
  void* Mmap(size_t length, off_t offset) override;
  void Munmap(void* address, size_t length) override;
  int Poll(int timeout_ms) override;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

}  // namespace panoptes::hw
