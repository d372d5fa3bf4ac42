// `panoptes dataset`: datasets (docs/formats.md) checked as a reader sees them.
#include <cstdio>
#include <memory>
#include <optional>

#include "core/io/dataset_check.h"
#include "core/io/ros/dataset_rosbag.h"
#include "validation/cli/commands.h"

namespace panoptes::cli {

void RegisterDataset(CLI::App& app) {
  auto* ds = app.add_subcommand("dataset", "Datasets (docs/formats.md): check one as calibrate rig and pano read it; from and to ROS bags.");
  ds->require_subcommand(1);
  struct Opts {
    std::string dir, bag, map, out, compression = "lz4";
    bool decode = false;
  };
  auto o = std::make_shared<Opts>();
  auto* check = ds->add_subcommand("check", "Read a dataset strictly and print, per sequence and sensor, the sample count, the time "
                                            "range and rate, gaps (intervals over twice the median), frames lost by the camera's "
                                            "counter and files in data/ no row lists. Exit 2 naming the file and line of the first error.");
  check->add_option("DIR", o->dir, "dataset directory")->required();
  check->add_flag("--decode", o->decode, "decode every frame and scan as well (slow on a long recording)");
  check->callback([o] {
    const auto summary = io::CheckDataset(o->dir, o->decode);
    std::printf("%s", io::FormatSummary(summary).c_str());
    std::printf("%s: %zu streams read\n", o->dir.c_str(), summary.streams.size());
  });

  auto* from = ds->add_subcommand("from-rosbag", "A dataset from a ROS 1 bag (format 2.0; bz2, lz4 or no compression; no ROS installation "
                                                 "needed): sensor_msgs/Image, CompressedImage, Imu, PointCloud2, Range and "
                                                 "velodyne_msgs/VelodyneScan (the project's VLP-16 decoder). Header stamps are the rig "
                                                 "time, the bag's record time the frames' host time. --map says which topic is which "
                                                 "sensor (docs/formats.md); a bag from to-rosbag needs none; without either the bag's "
                                                 "topics are listed with their types and counts.");
  from->add_option("--bag", o->bag, "the bag")->required();
  from->add_option("--map", o->map, "topics.yaml: the rig's sensors and sequences by topic")->check(CLI::ExistingFile);
  from->add_option("--out", o->out, "the dataset directory to write (must not hold a dataset)");
  from->callback([o] {
    const io::ros::BagReader bag(o->bag);
    if (o->map.empty() && !io::ros::CarriesDataset(bag) && o->out.empty()) {
      std::printf("%s", io::ros::FormatBagTopics(bag).c_str());
      return;
    }
    if (o->out.empty()) throw InputError("dataset from-rosbag", "--out is required to write a dataset");
    if (o->map.empty() && !io::ros::CarriesDataset(bag))
      throw InputError(o->bag, "carries no dataset description: say which topic is which sensor with --map (its topics: run without --out)");
    std::optional<io::ros::RosbagMap> map;
    if (!o->map.empty()) map = io::ros::ReadRosbagMap(o->map);
    const auto r = io::ros::DatasetFromRosbag(bag, map ? &*map : nullptr, o->out);
    std::printf("%s", io::ros::FormatFromRosbag(r).c_str());
    std::printf("%s: dataset written from %s%s\n", o->out.c_str(), o->bag.c_str(), r.embedded ? " (its own description)" : "");
  });

  auto* to = ds->add_subcommand("to-rosbag", "A ROS 1 bag of every sequence of a dataset: frames as sensor_msgs/Image, IMU samples as "
                                             "sensor_msgs/Imu, lidar revolutions as sensor_msgs/PointCloud2, rangefinder readings as "
                                             "sensor_msgs/Range on /<sequence>/<sensor>/..., recorded at their stamps, and the "
                                             "dataset's description under /panoptes/ (from-rosbag reads it back without a map).");
  to->add_option("--dataset", o->dir, "the dataset directory")->required()->check(CLI::ExistingDirectory);
  to->add_option("--out", o->out, "the bag to write")->required();
  to->add_option("--compression", o->compression, "chunk compression: none, bz2 or lz4")->capture_default_str();
  to->callback([o] {
    const auto counts = io::ros::DatasetToRosbag(o->dir, o->out, io::ros::ParseBagCompression(o->compression, "--compression"));
    size_t total = 0;
    for (const auto& [topic, n] : counts) std::printf("  %s: %zu messages\n", topic.c_str(), n), total += n;
    std::printf("%s: %zu messages on %zu topics\n", o->out.c_str(), total, counts.size());
  });
}

}  // namespace panoptes::cli
