#include "hw/emulators/gv_fake_camera.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <arv.h>

#include <cerrno>
#include <cmath>
#include <cstring>

#include "core/common/error.h"

namespace panoptes::hw {
namespace {

bool IsLoopbackV4(const std::string& address) {
  in_addr a{};
  return ::inet_pton(AF_INET, address.c_str(), &a) == 1 && (ntohl(a.s_addr) >> 24) == 127;
}

// The GVCP port (UDP 3956) on `address` is free: Aravis ignores a failed bind of its GVCP
// socket (the camera would then be deaf), so it is tried here first.
bool GvcpPortFree(const std::string& address) {
  const int fd = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  sockaddr_in sa{};
  sa.sin_family = AF_INET;
  sa.sin_port = htons(3956);
  ::inet_pton(AF_INET, address.c_str(), &sa.sin_addr);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa) == 0;
  ::close(fd);
  return ok;
}

}  // namespace

bool GvFakeCameraOptions::IsValid(std::string* why) const {
  if (!IsLoopbackV4(address)) return *why = "address must be an IPv4 address in 127.0.0.0/8 (loopback only)", false;
  if (serial.empty() || serial.size() > 15) return *why = "serial must be 1..15 characters (GVBS serial field)", false;
  if (!frame) return *why = "no frame generator", false;
  if (width < 0 || height < 0 || width > ARV_FAKE_CAMERA_SENSOR_WIDTH || height > ARV_FAKE_CAMERA_SENSOR_HEIGHT)
    return *why = "width/height must be 0..2048 (the fake sensor)", false;
  if (!(gvsp_lost_packet_ratio >= 0 && gvsp_lost_packet_ratio <= 1)) return *why = "gvsp_lost_packet_ratio must be in [0, 1]", false;
  if (!(trigger_check_hz > 0 && trigger_check_hz <= 10'000)) return *why = "trigger_check_hz must be in (0, 10 kHz]", false;
  return true;
}

GvFakeCamera::GvFakeCamera(GvFakeCameraOptions options) : o_(std::move(options)) {
  const std::string source = "gv fake camera " + o_.address;
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), source, why);
  if (o_.width == 0 || o_.height == 0) {
    const cv::Mat first = o_.frame(0, 0);
    o_.width = first.cols, o_.height = first.rows;
    PANOPTES_INPUT_CHECK(o_.width > 0 && o_.height > 0 && o_.width <= ARV_FAKE_CAMERA_SENSOR_WIDTH && o_.height <= ARV_FAKE_CAMERA_SENSOR_HEIGHT,
                         source, "frame(0) is " << o_.width << "x" << o_.height << ", not within 2048x2048");
  }
  PANOPTES_INPUT_CHECK(GvcpPortFree(o_.address), source, "UDP 3956 (GVCP) is taken: " << std::strerror(errno));
  cam_ = arv_gv_fake_camera_new_full(o_.address.c_str(), o_.serial.c_str(), nullptr);
  if (!arv_gv_fake_camera_is_running(cam_)) {
    g_object_unref(cam_);
    throw InputError(source, "no network interface holds this address (Aravis binds an interface's; add it to lo)");
  }
  ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(cam_);
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, guint32(o_.width));
  arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, guint32(o_.height));
  arv_fake_camera_set_trigger_frequency(fake, o_.trigger_check_hz);
  arv_fake_camera_set_fill_pattern(fake, &GvFakeCamera::Fill, this);
  if (o_.loss_seed != 0) g_random_set_seed(o_.loss_seed);
  SetPacketLossRatio(o_.gvsp_lost_packet_ratio);
}

GvFakeCamera::~GvFakeCamera() {
  arv_fake_camera_set_fill_pattern(arv_gv_fake_camera_get_fake_camera(cam_), nullptr, nullptr);  // back to Aravis's ramp
  g_object_unref(cam_);  // joins the fake camera's thread, closes its sockets
}

void GvFakeCamera::SetPacketLossRatio(double ratio) {
  PANOPTES_INPUT_CHECK(ratio >= 0 && ratio <= 1, "gv fake camera " + o_.address, "packet loss ratio " << ratio << " not in [0, 1]");
  g_object_set(cam_, "gvsp-lost-ratio", ratio, nullptr);
}

int64_t GvFakeCamera::FrameIndex(uint64_t block_id) const {
  const int64_t first = first_id_;
  return first < 0 ? -1 : (int64_t(block_id) - first + 65535) % 65535;
}

// The buffer is the fake camera's own, of PayloadSize (it checked before calling); its size as
// arv_buffer_get_data reports it is the received size, 0 here.
void GvFakeCamera::Fill(ArvBuffer* buffer, void* self_data, uint32_t, uint32_t, uint32_t pixel_format) {
  auto* self = static_cast<GvFakeCamera*>(self_data);
  const int64_t k = self->frames_++;
  if (k == 0) self->first_id_ = int64_t(arv_buffer_get_frame_id(buffer));
  if (self->o_.retime) arv_buffer_set_timestamp(buffer, uint64_t(self->o_.retime(int64_t(arv_buffer_get_timestamp(buffer)))));
  const size_t payload = arv_fake_camera_get_payload(arv_gv_fake_camera_get_fake_camera(self->cam_));
  auto* data = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
  const int type = pixel_format == ARV_PIXEL_FORMAT_MONO_8 ? CV_8UC1 : pixel_format == ARV_PIXEL_FORMAT_MONO_16 ? CV_16UC1 : -1;
  const int w = arv_buffer_get_image_width(buffer), h = arv_buffer_get_image_height(buffer);
  if (type >= 0 && size_t(w) * size_t(h) * CV_ELEM_SIZE(type) == payload) {
    cv::Mat out(h, w, type, data);
    try {  // never throw through Aravis's C thread
      const cv::Mat img = self->o_.frame(k, int64_t(arv_buffer_get_timestamp(buffer)));
      if (img.rows == h && img.cols == w && img.type() == type) return img.copyTo(out);
    } catch (...) {
    }
  }
  ++self->fill_errors_;
  std::memset(data, 0, payload);
}

}  // namespace panoptes::hw
