#include "core/io/dataset_check.h"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <set>
#include <sstream>

#include <opencv2/imgcodecs.hpp>

#include "core/common/error.h"
#include "core/io/pcd.h"
#include "core/common/statistics.h"

namespace panoptes::io {
namespace fs = std::filesystem;
namespace {

void Summarise(const std::vector<int64_t>& t, StreamSummary* s) {
  s->samples = int64_t(t.size());
  if (t.empty()) return;
  s->t_first_ns = t.front();
  s->t_last_ns = t.back();
  if (t.size() < 2) return;
  std::vector<int64_t> dt(t.size() - 1);
  for (size_t i = 1; i < t.size(); ++i) dt[i - 1] = t[i] - t[i - 1];
  const double median = Median(dt);
  s->median_interval_s = median * 1e-9;
  for (size_t i = 0; i < dt.size(); ++i)
    if (dt[i] > 2 * median) {
      ++s->gaps;
      s->longest_gap_s = std::max(s->longest_gap_s, dt[i] * 1e-9);
      if (s->first_gaps.size() < 5) s->first_gaps.push_back({t[i], t[i + 1]});
    }
}

}  // namespace

DatasetSummary CheckDataset(const std::string& dir, bool decode_images) {
  const DatasetReader r(dir);
  DatasetSummary out;
  for (const auto& seq : r.description().sequences)
    for (const auto& [name, info] : r.Sensors(seq.name)) {
      StreamSummary s;
      s.sequence = seq.name;
      s.sensor = name;
      s.type = info.type;
      std::vector<int64_t> t;
      if (info.type == SensorType::kCamera || info.type == SensorType::kLidar) {
        const auto files = r.Frames(seq.name, name);
        std::set<std::string> listed;
        int64_t lost = 0;
        bool counted = false;
        for (size_t i = 0; i < files.size(); ++i) {
          const auto& f = files[i];
          t.push_back(f.t_ns);
          listed.insert(fs::path(f.path).filename().string());
          std::error_code ec;
          const auto bytes = fs::file_size(f.path, ec);
          PANOPTES_INPUT_CHECK(!ec && bytes > 0, f.path, (ec ? "cannot be read: " + ec.message() : std::string("is empty")));
          if (decode_images && info.type == SensorType::kCamera)
            PANOPTES_INPUT_CHECK(!cv::imread(f.path, cv::IMREAD_UNCHANGED).empty(), f.path, "cannot read or decode image");
          if (decode_images && info.type == SensorType::kLidar) ReadPcd(f.path);
          if (i > 0 && f.meta.frame_counter >= 0 && files[i - 1].meta.frame_counter >= 0) {
            const int64_t step = f.meta.frame_counter - files[i - 1].meta.frame_counter;
            if (step > 0)
              lost += step - 1;
            else
              ++s.counter_resets;
            counted = true;
          }
        }
        if (counted) s.lost_frames = lost;
        std::error_code ec;
        const fs::path data = fs::path(r.SensorDir(seq.name, name)) / "data";
        for (fs::directory_iterator it(data, ec), end; !ec && it != end; it.increment(ec))
          if (!listed.count(it->path().filename().string())) ++s.unlisted_files;
        PANOPTES_INPUT_CHECK(!ec, data.string(), "cannot be listed: " << ec.message());
      } else if (info.type == SensorType::kImu) {
        for (const auto& x : r.Imu(seq.name, name)) t.push_back(x.t_ns);
      } else if (info.type == SensorType::kRangefinder) {
        for (const auto& x : r.Ranges(seq.name, name)) t.push_back(x.t_ns);
      } else {
        for (const auto& x : r.TargetHolds(seq.name, name)) t.push_back(x.t0_ns);
      }
      Summarise(t, &s);
      out.streams.push_back(std::move(s));
    }
  return out;
}

std::string FormatSummary(const DatasetSummary& summary) {
  std::ostringstream o;
  for (const auto& s : summary.streams) {
    char line[512];
    std::snprintf(line, sizeof line, "%s/%s (%s): %lld samples, %.3f s", s.sequence.c_str(), s.sensor.c_str(), SensorTypeName(s.type),
                  static_cast<long long>(s.samples), (s.t_last_ns - s.t_first_ns) * 1e-9);
    o << line;
    if (s.median_interval_s > 0) {
      std::snprintf(line, sizeof line, ", %.4g Hz", 1 / s.median_interval_s);
      o << line;
    }
    if (s.gaps > 0) {
      std::snprintf(line, sizeof line, ", %lld gaps (longest %.3f s, first after t_ns %lld)", static_cast<long long>(s.gaps), s.longest_gap_s,
                    static_cast<long long>(s.first_gaps[0].first));
      o << line;
    }
    if (s.lost_frames > 0) o << ", " << s.lost_frames << " frames lost (counter)";
    if (s.counter_resets > 0) o << ", " << s.counter_resets << " frame counter resets";
    if (s.unlisted_files > 0) o << ", " << s.unlisted_files << " files in data/ not listed";
    o << "\n";
  }
  return o.str();
}

}  // namespace panoptes::io
