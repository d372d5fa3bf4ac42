// Numeric column files: whitespace- or comma-separated, '#' comment lines and blank lines
// skipped. Used for IMU records and Allan input.
#pragma once

#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/imu/gyro_attitude.h"
#include "core/rig/measurements.h"

namespace panoptes::io {

// Rows of numbers. Throws InputError("<path>:<line>") on a token that is not a number or a row
// whose column count differs from the first row.
std::vector<std::vector<double>> ReadNumericColumns(const std::string& path);

}  // namespace panoptes::io

namespace panoptes::io {

// Unit of a timestamp column.
enum class TimeUnit { kSeconds, kMilliseconds, kMicroseconds, kNanoseconds };
double SecondsPer(TimeUnit unit);
const char* TimeUnitName(TimeUnit unit);                                  // "s", "ms", "us", "ns"
TimeUnit TimeUnitFromName(const std::string& name, const std::string& source);  // throws InputError(source)

struct UniformSeriesOptions {
  int value_column = -1;  // 0-based column of the samples; -1: the last column
  // > 0: the sample rate (Hz); timestamps, if any, are not read. 0: column 0 holds timestamps.
  double rate_hz = 0;
  // Unit of the timestamps. Unset: taken from a header naming it in brackets (EuRoC's
  // "#timestamp [ns],..."), else seconds.
  bool has_time_unit = false;
  TimeUnit time_unit = TimeUnit::kSeconds;
  // Every sample interval must lie within this fraction of the mean interval (gaps and dropped
  // samples are not supported by the Allan statistics).
  double max_interval_deviation = 0.1;
  // A mean sample interval outside [min, max] seconds is implausible for a sensor record: the
  // timestamps are most likely in another unit (e.g. nanoseconds read as seconds).
  double min_interval_s = 1e-6;
  double max_interval_s = 86400;

  bool IsValid(std::string* why) const;
};

struct UniformSeries {
  std::vector<double> values;
  double tau0_s = 0;  // sample interval, seconds
  TimeUnit time_unit = TimeUnit::kSeconds;
  bool time_unit_from_header = false;
  int columns = 0;   // per row
  int value_column = 0;
};

// Reads one column of a uniformly sampled record (whitespace / comma separated, '#' comments,
// one header row of names allowed first), streaming: only the time and value columns are parsed
// (std::from_chars), memory ~ 8 bytes per sample. Throws InputError("<path>:<line>") on a bad
// number, a ragged row, non-increasing or non-uniform timestamps, and InputError(path) on an
// implausible sample interval (naming the unit it assumed and how to give another).
UniformSeries ReadUniformSeries(const std::string& path, const UniformSeriesOptions& options);

enum class ImuTriad { kGyro, kAccel };

struct ImuRecordOptions {
  ImuTriad triad = ImuTriad::kAccel;  // which triad a 4-column 't x y z' file holds
  // Unit of the timestamps; unset: the header's ("#timestamp [ns]"), else seconds.
  bool has_time_unit = false;
  TimeUnit time_unit = TimeUnit::kSeconds;
};

struct ImuRecordFile {
  std::vector<rig::ImuSample> samples;  // t_ns on the file's clock
  bool euroc = false;                   // 7 columns: t, w_xyz, a_xyz (EuRoC imu0/data.csv)
  TimeUnit time_unit = TimeUnit::kSeconds;
  bool time_unit_from_header = false;
  // Origin of the seconds the calibrations work in: 0, or the first sample's t_ns when the
  // clock is an epoch (beyond 1e6 s), where double seconds would lose sub-microsecond precision.
  int64_t time_origin_ns = 0;
  std::vector<double> SecondsSinceOrigin() const;
  std::vector<Eigen::Vector3d> Triad(ImuTriad triad) const;
};

// An IMU recording: rows 't x y z' (4 columns; the triad named in the options) or EuRoC's
// imu0/data.csv (7 columns, '#timestamp [ns]' header). Streaming like ReadUniformSeries. Throws
// InputError("<path>:<line>") on a bad number, a ragged row or non-increasing timestamps.
ImuRecordFile ReadImuRecord(const std::string& path, const ImuRecordOptions& options);

// Rotation segments of a turntable record given by the user: rows 't0 t1 axis sign' (seconds
// inside [t_first_s, t_last_s], t0 < t1; axis 0 / 1 / 2 = x / y / z; sign +1 / -1). Throws
// InputError("<path>: segment K") naming the bad row.
std::vector<imu::RotationSegment> ReadRotationSegments(const std::string& path, double t_first_s, double t_last_s);

}  // namespace panoptes::io
