#include "hw/camera/aravis_camera.h"

#include <arv.h>

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "core/common/error.h"

namespace panoptes::hw {
namespace {

// An Aravis GError as an InputError "<camera id>: <feature>: <message>" on one line; freed here.
[[noreturn]] void Throw(const std::string& id, const std::string& feature, GError* error) {
  std::string message = error->message != nullptr ? error->message : "(no message)";
  g_error_free(error);
  std::replace(message.begin(), message.end(), '\n', ' ');
  throw InputError(id, feature + ": " + message);
}

// Runs an Aravis call that reports through GError** and throws on an error.
template <class F>
auto Arv(const std::string& id, const std::string& feature, F&& call) {
  GError* error = nullptr;
  if constexpr (std::is_void_v<std::invoke_result_t<F, GError**>>) {
    call(&error);
    if (error != nullptr) Throw(id, feature, error);
  } else {
    auto result = call(&error);
    if (error != nullptr) Throw(id, feature, error);
    return result;
  }
}

const char* StatusName(ArvBufferStatus status) {
  switch (status) {
    case ARV_BUFFER_STATUS_SUCCESS: return "success";
    case ARV_BUFFER_STATUS_CLEARED: return "cleared";
    case ARV_BUFFER_STATUS_TIMEOUT: return "timeout";  // the stream's frame retention ran out
    case ARV_BUFFER_STATUS_MISSING_PACKETS: return "missing_packets";
    case ARV_BUFFER_STATUS_WRONG_PACKET_ID: return "wrong_packet_id";
    case ARV_BUFFER_STATUS_SIZE_MISMATCH: return "size_mismatch";
    case ARV_BUFFER_STATUS_FILLING: return "filling";
    case ARV_BUFFER_STATUS_ABORTED: return "aborted";
    default: return "unknown";
  }
}

struct ImageView {
  int type = -1, width = 0, height = 0;
  size_t step = 0;
  const void* data = nullptr;
};

// Why a popped buffer is not a frame (nullptr: it is one, described in *v). Only a complete
// buffer (every GVSP packet of the block received) with an image payload is.
const char* Inspect(ArvBuffer* buffer, ImageView* v) {
  const ArvBufferStatus status = arv_buffer_get_status(buffer);
  if (status != ARV_BUFFER_STATUS_SUCCESS) return StatusName(status);
  if (arv_buffer_get_payload_type(buffer) != ARV_BUFFER_PAYLOAD_TYPE_IMAGE) return "not_image";
  const ArvPixelFormat format = arv_buffer_get_image_pixel_format(buffer);
  v->type = format == ARV_PIXEL_FORMAT_MONO_8 ? CV_8UC1 : format == ARV_PIXEL_FORMAT_MONO_16 ? CV_16UC1 : -1;
  if (v->type < 0) return "pixel_format";
  size_t size = 0;
  v->data = arv_buffer_get_image_data(buffer, &size);
  v->width = arv_buffer_get_image_width(buffer), v->height = arv_buffer_get_image_height(buffer);
  gint x_padding = 0, y_padding = 0;  // GVSP image leader: bytes after each row / the image
  arv_buffer_get_image_padding(buffer, &x_padding, &y_padding);
  const size_t row = size_t(std::max(v->width, 0)) * CV_ELEM_SIZE(v->type);
  v->step = row + size_t(std::max(x_padding, 0));
  if (v->width <= 0 || v->height <= 0 || v->data == nullptr || v->step * size_t(v->height - 1) + row > size) return "image_size";
  return nullptr;
}

}  // namespace

bool AravisCameraOptions::IsValid(std::string* why) const {
  if (id.empty()) return *why = "no camera id (Aravis would open whichever camera it finds first)", false;
  if (pixel_format != "Mono8" && pixel_format != "Mono16")
    return *why = "pixel format '" + pixel_format + "' not supported (Mono8 or Mono16)", false;
  if (!std::isnan(exposure_us) && !(exposure_us > 0)) return *why = "exposure_us must be > 0 or NaN", false;
  if (!std::isnan(gain_db) && !(gain_db >= 0)) return *why = "gain_db must be >= 0 or NaN (Aravis ignores a negative gain)", false;
  if (!std::isnan(frame_rate_hz) && !(frame_rate_hz > 0)) return *why = "frame_rate_hz must be > 0 or NaN", false;
  if (buffers < 2 || buffers > 256) return *why = "buffers must be 2..256", false;
  if (timeout.count() <= 0 || timeout.count() > 60'000) return *why = "timeout must be in (0, 60 s]", false;
  return true;
}

int64_t AravisCameraStats::Incomplete() const {
  int64_t n = 0;
  for (const auto& [status, count] : incomplete) n += count;
  return n;
}

void AravisCamera::Unref::operator()(void* object) const { g_object_unref(object); }

AravisCamera::AravisCamera(AravisCameraOptions options) : o_(std::move(options)) {
  std::string why;
  PANOPTES_INPUT_CHECK(o_.IsValid(&why), o_.id.empty() ? std::string("aravis camera") : o_.id, why);
  camera_.reset(Arv(o_.id, "cannot open", [&](GError** e) { return arv_camera_new(o_.id.c_str(), e); }));
  PANOPTES_INPUT_CHECK(camera_ != nullptr, o_.id, "cannot open: no such camera");
  Configure();
  const guint payload = Arv(o_.id, "PayloadSize", [&](GError** e) { return arv_camera_get_payload(camera_.get(), e); });
  stream_.reset(Arv(o_.id, "stream", [&](GError** e) { return arv_camera_create_stream(camera_.get(), nullptr, nullptr, e); }));
  PANOPTES_INPUT_CHECK(stream_ != nullptr, o_.id, "stream: cannot create");
  if (ARV_IS_GV_STREAM(stream_.get()))
    g_object_set(stream_.get(), "packet-resend", o_.gv_packet_resend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS : ARV_GV_STREAM_PACKET_RESEND_NEVER,
                 nullptr);
  for (int i = 0; i < o_.buffers; ++i) arv_stream_push_buffer(stream_.get(), arv_buffer_new_allocate(payload));
}

AravisCamera::~AravisCamera() {
  if (acquiring_) {
    GError* error = nullptr;  // a camera gone already: nothing to stop
    arv_camera_stop_acquisition(camera_.get(), &error);
    g_clear_error(&error);
  }
  stream_.reset();  // joins the stream thread, frees its buffers; then the camera (control released)
}

// SFNC features in the order they constrain each other: the frame rate before the trigger
// (Aravis clears the triggers when it sets a rate), each value read back as the camera took it.
void AravisCamera::Configure() {
  ArvCamera* c = camera_.get();
  const std::string& id = o_.id;
  Arv(id, "AcquisitionMode", [&](GError** e) { arv_camera_set_acquisition_mode(c, ARV_ACQUISITION_MODE_CONTINUOUS, e); });
  Arv(id, "PixelFormat " + o_.pixel_format, [&](GError** e) { arv_camera_set_pixel_format_from_string(c, o_.pixel_format.c_str(), e); });
  const bool has_exposure = Arv(id, "ExposureTime", [&](GError** e) { return arv_camera_is_exposure_time_available(c, e); });
  PANOPTES_INPUT_CHECK(has_exposure || std::isnan(o_.exposure_us), id, "ExposureTime: not available on this camera");
  if (has_exposure) {
    if (!std::isnan(o_.exposure_us)) {
      if (Arv(id, "ExposureAuto", [&](GError** e) { return arv_camera_is_exposure_auto_available(c, e); }))
        Arv(id, "ExposureAuto", [&](GError** e) { arv_camera_set_exposure_time_auto(c, ARV_AUTO_OFF, e); });
      Arv(id, "ExposureTime", [&](GError** e) { arv_camera_set_exposure_time(c, o_.exposure_us, e); });
    }
    exposure_us_ = Arv(id, "ExposureTime", [&](GError** e) { return arv_camera_get_exposure_time(c, e); });
  }
  const bool has_gain = Arv(id, "Gain", [&](GError** e) { return arv_camera_is_gain_available(c, e); });
  PANOPTES_INPUT_CHECK(has_gain || std::isnan(o_.gain_db), id, "Gain: not available on this camera");
  if (has_gain) {
    if (!std::isnan(o_.gain_db)) {
      if (Arv(id, "GainAuto", [&](GError** e) { return arv_camera_is_gain_auto_available(c, e); }))
        Arv(id, "GainAuto", [&](GError** e) { arv_camera_set_gain_auto(c, ARV_AUTO_OFF, e); });
      Arv(id, "Gain", [&](GError** e) { arv_camera_set_gain(c, o_.gain_db, e); });
    }
    gain_ = Arv(id, "Gain", [&](GError** e) { return arv_camera_get_gain(c, e); });
  }
  const bool has_rate = Arv(id, "AcquisitionFrameRate", [&](GError** e) { return arv_camera_is_frame_rate_available(c, e); });
  PANOPTES_INPUT_CHECK(has_rate || std::isnan(o_.frame_rate_hz), id, "AcquisitionFrameRate: not available on this camera");
  if (has_rate) {
    if (!std::isnan(o_.frame_rate_hz))
      Arv(id, "AcquisitionFrameRate", [&](GError** e) { arv_camera_set_frame_rate(c, o_.frame_rate_hz, e); });
    frame_rate_hz_ = Arv(id, "AcquisitionFrameRate", [&](GError** e) { return arv_camera_get_frame_rate(c, e); });
  }
  if (o_.trigger_software)
    Arv(id, "TriggerSource Software", [&](GError** e) { arv_camera_set_trigger(c, "Software", e); });
  else
    Arv(id, "TriggerMode Off", [&](GError** e) { arv_camera_clear_triggers(c, e); });
  gint x = 0, y = 0;
  Arv(id, "Width/Height", [&](GError** e) { arv_camera_get_region(c, &x, &y, &width_, &height_, e); });
}

void AravisCamera::Start() {
  Arv(o_.id, "AcquisitionStart", [&](GError** e) { arv_camera_start_acquisition(camera_.get(), e); });
  acquiring_ = true;
  last_id_.reset();  // a camera may restart its block ids with an acquisition
  dropped_since_good_ = 0;
}

void AravisCamera::Stop() {
  acquiring_ = false;
  Arv(o_.id, "AcquisitionStop", [&](GError** e) { arv_camera_stop_acquisition(camera_.get(), e); });
}

void AravisCamera::SoftwareTrigger() {
  PANOPTES_INPUT_CHECK(o_.trigger_software, o_.id, "TriggerSoftware: the camera is free-running (trigger_software off)");
  Arv(o_.id, "TriggerSoftware", [&](GError** e) { arv_camera_software_trigger(camera_.get(), e); });
}

std::optional<rig::ImageFrame> AravisCamera::Next(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(deadline - std::chrono::steady_clock::now());
    ArvBuffer* buffer = arv_stream_timeout_pop_buffer(stream_.get(), guint64(std::max<int64_t>(left.count(), 0)));
    if (buffer == nullptr) break;
    auto frame = ToFrame(buffer);
    arv_stream_push_buffer(stream_.get(), buffer);  // back to the stream's input queue
    if (frame) return frame;
    if (left.count() <= 0) break;  // a flood of bad buffers still ends at the deadline
  }
  ++stats_.timeouts;
  return std::nullopt;
}

// GigE Vision 1.x block ids are 16 bits and skip 0 when they wrap; 2.x extended ids are 64 bits.
// Frames the stream dropped whole (an underrun, every packet lost) show only as such a gap.
void AravisCamera::CountGap(uint64_t id) {
  if (last_id_ && id != *last_id_) {
    const uint64_t last = *last_id_;
    const uint64_t gap = id > last ? id - last - 1 : (last <= 65535 ? 65535 - last + id - 1 : 0);
    stats_.lost += std::max<int64_t>(int64_t(gap) - dropped_since_good_, 0);
  }
  last_id_ = id;
  dropped_since_good_ = 0;
}

std::optional<rig::ImageFrame> AravisCamera::ToFrame(ArvBuffer* buffer) {
  ImageView v;
  if (const char* why = Inspect(buffer, &v)) {
    ++stats_.incomplete[why];
    ++dropped_since_good_;
    return std::nullopt;
  }
  CountGap(arv_buffer_get_frame_id(buffer));
  ++stats_.frames;
  rig::ImageFrame f;
  f.sensor = o_.sensor;
  f.image = cv::Mat(v.height, v.width, v.type, const_cast<void*>(v.data), v.step).clone();  // the buffer is requeued at once
  f.meta.device_t_ns = int64_t(arv_buffer_get_timestamp(buffer));       // GVSP leader: camera ticks -> ns
  f.meta.host_t_ns = int64_t(arv_buffer_get_system_timestamp(buffer));  // leader received (CLOCK_REALTIME)
  f.meta.frame_counter = int64_t(arv_buffer_get_frame_id(buffer));      // GVSP block id
  f.meta.exposure_us = exposure_us_;
  f.meta.gain_db = gain_;
  f.t_ns = f.meta.host_t_ns;
  return f;
}

AravisCameraStats AravisCamera::stats() const {
  AravisCameraStats s = stats_;
  guint64 completed = 0, failures = 0, underruns = 0;
  arv_stream_get_statistics(stream_.get(), &completed, &failures, &underruns);
  s.stream_completed = int64_t(completed), s.stream_failures = int64_t(failures), s.stream_underruns = int64_t(underruns);
  if (ARV_IS_GV_STREAM(stream_.get())) {
    const auto info = [&](const char* name) { return int64_t(arv_stream_get_info_uint64_by_name(stream_.get(), name)); };
    s.gv_missing_packets = info("n_missing_packets");
    s.gv_resend_requests = info("n_resend_requests");
    s.gv_resent_packets = info("n_resent_packets");
    s.gv_missing_frames = info("n_missing_frames");
  }
  return s;
}

}  // namespace panoptes::hw
