#include "core/io/columns.h"

#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <sstream>
#include <string_view>

#include "core/common/error.h"
#include "core/io/text_table.h"

namespace panoptes::io {

std::vector<std::vector<double>> ReadNumericColumns(const std::string& path) {
  TextLines lines(path);
  std::vector<std::vector<double>> rows;
  std::vector<std::string_view> fields;
  for (std::string_view line; lines.Next(&line);) {
    if (!IsDataLine(line)) continue;
    SplitFields(line, Separators::kBlankOrComma, &fields);
    std::vector<double> row;
    for (const std::string_view f : fields) {
      const auto v = ParseDouble(f);
      if (!v) {
        // A header row of names (e.g. EuRoC's "#timestamp [ns],w_RS_S_x ...") is allowed first.
        PANOPTES_INPUT_CHECK(rows.empty() && row.empty(), lines.where(), "'" << f.substr(0, 20) << "' is not a number");
        row.clear();
        break;
      }
      row.push_back(*v);
    }
    if (row.empty()) continue;
    PANOPTES_INPUT_CHECK(rows.empty() || row.size() == rows[0].size(), lines.where(),
                         "has " << row.size() << " columns, the first row has " << rows[0].size());
    rows.push_back(std::move(row));
  }
  PANOPTES_INPUT_CHECK(!rows.empty(), path, "holds no numeric rows");
  return rows;
}

}  // namespace panoptes::io

namespace panoptes::io {

double SecondsPer(TimeUnit u) {
  switch (u) {
    case TimeUnit::kSeconds: return 1.0;
    case TimeUnit::kMilliseconds: return 1e-3;
    case TimeUnit::kMicroseconds: return 1e-6;
    case TimeUnit::kNanoseconds: return 1e-9;
  }
  return 1.0;
}

const char* TimeUnitName(TimeUnit u) {
  switch (u) {
    case TimeUnit::kSeconds: return "s";
    case TimeUnit::kMilliseconds: return "ms";
    case TimeUnit::kMicroseconds: return "us";
    case TimeUnit::kNanoseconds: return "ns";
  }
  return "s";
}

TimeUnit TimeUnitFromName(const std::string& name, const std::string& source) {
  for (TimeUnit u : {TimeUnit::kSeconds, TimeUnit::kMilliseconds, TimeUnit::kMicroseconds, TimeUnit::kNanoseconds})
    if (name == TimeUnitName(u)) return u;
  throw InputError(source, "time unit '" + name + "' is not one of s, ms, us, ns");
}

bool UniformSeriesOptions::IsValid(std::string* why) const {
  std::ostringstream os;
  if (value_column < -1) os << "value_column = " << value_column << " must be >= 0 (or -1: the last)";
  else if (!(rate_hz >= 0) || !std::isfinite(rate_hz)) os << "rate_hz = " << rate_hz << " must be >= 0 (0: timestamps)";
  else if (!(max_interval_deviation > 0 && max_interval_deviation < 1))
    os << "max_interval_deviation = " << max_interval_deviation << " must be in (0, 1)";
  else if (!(min_interval_s > 0 && max_interval_s > min_interval_s))
    os << "plausible interval [" << min_interval_s << ", " << max_interval_s << "] s must be positive and non-empty";
  else return true;
  if (why) *why = os.str();
  return false;
}

namespace {

// The unit in brackets after the first column's name of a header ("#timestamp [ns],..."), if any.
bool HeaderTimeUnit(std::string_view line, TimeUnit* unit) {
  const auto end_of_first = line.find(',');
  const std::string_view first = line.substr(0, end_of_first);
  const auto open = first.find('['), close = first.find(']');
  if (open == std::string_view::npos || close == std::string_view::npos || close < open) return false;
  std::string name(first.substr(open + 1, close - open - 1));
  if (name == "µs") name = "us";
  for (TimeUnit u : {TimeUnit::kSeconds, TimeUnit::kMilliseconds, TimeUnit::kMicroseconds, TimeUnit::kNanoseconds})
    if (name == TimeUnitName(u)) {
      *unit = u;
      return true;
    }
  return false;
}

// Streams the data rows of a numeric-column file (core/io/text_table.h), handing `on_row` the
// fields of the wanted columns (indices; -1: the last column). '#' lines, rows of separators only
// and header rows of names before the data are skipped; a header naming a time unit in brackets
// after its first column ("#timestamp [ns],...") sets `header_unit`. The first data row is checked
// in full and fixes the column count; later rows must match it and only the wanted fields are
// parsed by the caller. Comma-separated files (EuRoC) are split at every comma from then on.
// `required_count`: the first wanted columns that must exist; the others are left empty where a
// file has fewer columns.
template <typename OnRow>
void ScanColumns(const std::string& path, std::vector<int> wanted, size_t required_count, int* columns,
                 bool* has_header_unit, TimeUnit* header_unit, size_t* expected_rows, OnRow on_row) {
  const auto required = [&](size_t i) { return i < required_count; };
  TextLines lines(path);
  *columns = 0;
  *has_header_unit = false;
  Separators separators = Separators::kBlankOrComma;
  std::vector<std::string_view> all, fields(wanted.size());
  for (std::string_view line; lines.Next(&line);) {
    if (!IsDataLine(line)) {
      const size_t hash = line.find('#');
      if (*columns == 0 && hash != std::string_view::npos && HeaderTimeUnit(line.substr(hash + 1), header_unit)) *has_header_unit = true;
      continue;
    }
    SplitFields(line, separators, &all);
    if (all.empty()) continue;  // a row of separators only (a spreadsheet's empty row)
    if (*columns == 0) {
      if (!ParseDouble(all[0])) {  // the header row
        if (HeaderTimeUnit(line, header_unit)) *has_header_unit = true;
        continue;
      }
      for (const std::string_view tok : all)
        PANOPTES_INPUT_CHECK(ParseDouble(tok), lines.where(), "'" << tok.substr(0, 20) << "' is not a number");
      *columns = int(all.size());
      for (size_t i = 0; i < wanted.size(); ++i) {
        if (wanted[i] < 0) wanted[i] = *columns - 1;
        PANOPTES_INPUT_CHECK(wanted[i] < *columns || !required(i), path,
                             "column " << wanted[i] << " does not exist (" << *columns << " columns)");
      }
      if (lines.file_bytes() > 0) *expected_rows = size_t(double(lines.file_bytes()) / double(line.size() + 1) * 1.05) + 16;
      // Comma-separated files (EuRoC): every comma separates, as in a dataset's data.csv.
      if (line.find_first_of(" \t;") == std::string_view::npos && *columns > 1) separators = Separators::kComma;
    } else {
      PANOPTES_INPUT_CHECK(int(all.size()) == *columns, lines.where(), "has " << all.size() << " columns, the first row has " << *columns);
    }
    for (size_t i = 0; i < wanted.size(); ++i) fields[i] = wanted[i] < int(all.size()) ? all[size_t(wanted[i])] : std::string_view();
    on_row(lines.line(), fields.data(), wanted.data());
  }
}

// "<path>:<line>", built only for an error message.
struct Where {
  const std::string& path;
  long line;
  std::string str() const { return path + ":" + std::to_string(line); }
};

// A number field, or an InputError naming the line.
double ParseNumber(std::string_view tok, const Where& where) {
  const auto v = ParseDouble(tok);
  PANOPTES_INPUT_CHECK(v, where.str(), "'" << tok.substr(0, 20) << "' is not a number");
  return *v;
}

// Timestamps: integers exactly (EuRoC's 1.4e18 ns exceed double's 2^53), decimals as doubles;
// the differences a record needs are taken in whichever holds every row.
class TimeColumn {
 public:
  void Add(std::string_view tok, const Where& where) {
    const auto as_int = ParseInt64(tok);
    const bool is_int = as_int.has_value();
    const int64_t i = as_int.value_or(0);
    const double d = is_int ? double(i) : ParseNumber(tok, where);
    PANOPTES_INPUT_CHECK(std::isfinite(d), where.str(), "timestamp is not a finite number");
    if (n_ == 0) first_i_ = i, first_d_ = d;
    all_int_ &= is_int;
    if (n_ > 0) {
      const double dt = all_int_ ? double(i - prev_i_) : d - prev_d_;
      PANOPTES_INPUT_CHECK(dt > 0, where.str(), "timestamps not strictly increasing (" << (all_int_ ? double(prev_i_) : prev_d_)
                                              << " then " << (all_int_ ? double(i) : d) << ")");
    }
    prev_i_ = i;
    prev_d_ = d;
    ++n_;
  }
  // Time of the last sample added since the first, in the file's unit.
  double SinceFirst() const { return all_int_ ? double(prev_i_ - first_i_) : prev_d_ - first_d_; }
  // The last sample's interval, in the file's unit (after at least two samples).
  size_t size() const { return n_; }

 private:
  bool all_int_ = true;
  int64_t first_i_ = 0, prev_i_ = 0;
  double first_d_ = 0, prev_d_ = 0;
  size_t n_ = 0;
};

}  // namespace

UniformSeries ReadUniformSeries(const std::string& path, const UniformSeriesOptions& o) {
  std::string why;
  PANOPTES_CHECK_MSG(o.IsValid(&why), why);
  UniformSeries s;
  const bool timed = o.rate_hz <= 0;
  std::vector<int> wanted = {o.value_column};
  if (timed) wanted.push_back(0);
  bool has_header_unit = false;
  TimeUnit header_unit = TimeUnit::kSeconds;
  size_t expected_rows = 0;
  TimeColumn time;
  double prev_since_first = 0, dt_min = 0, dt_max = 0;
  long dt_min_line = 0, dt_max_line = 0;
  ScanColumns(path, wanted, wanted.size(), &s.columns, &has_header_unit, &header_unit, &expected_rows,
              [&](long lineno, const std::string_view* f, const int* cols) {
                const Where where{path, lineno};
                if (s.values.empty()) {
                  s.value_column = cols[0];
                  PANOPTES_INPUT_CHECK(!timed || (s.columns >= 2 && s.value_column != 0), path,
                                       "without a sample rate, column 0 must hold timestamps and the data another column");
                  s.values.reserve(expected_rows);
                }
                const double v = ParseNumber(f[0], where);
                PANOPTES_INPUT_CHECK(std::isfinite(v), where.str(), "column " << s.value_column << " is not a finite number");
                if (timed) {
                  time.Add(f[1], where);
                  if (time.size() >= 2) {
                    const double since = time.SinceFirst(), dt = since - prev_since_first;
                    if (time.size() == 2 || dt < dt_min) dt_min = dt, dt_min_line = lineno;
                    if (time.size() == 2 || dt > dt_max) dt_max = dt, dt_max_line = lineno;
                    prev_since_first = since;
                  }
                }
                s.values.push_back(v);
              });
  PANOPTES_INPUT_CHECK(!s.values.empty(), path, "holds no numeric rows");
  s.time_unit = o.has_time_unit ? o.time_unit : has_header_unit ? header_unit : TimeUnit::kSeconds;
  s.time_unit_from_header = !o.has_time_unit && has_header_unit;
  if (!timed) {
    s.tau0_s = 1.0 / o.rate_hz;
    return s;
  }
  PANOPTES_INPUT_CHECK(s.values.size() >= 3, path, "needs at least 3 rows, got " << s.values.size());
  const double mean_dt = time.SinceFirst() / double(s.values.size() - 1);
  const double unit_s = SecondsPer(s.time_unit);
  s.tau0_s = mean_dt * unit_s;
  const std::string unit = TimeUnitName(s.time_unit);
  const std::string unit_origin = s.time_unit_from_header ? " (the header's unit)" : o.has_time_unit ? "" : " (assumed: no unit in a header)";
  PANOPTES_INPUT_CHECK(s.tau0_s >= o.min_interval_s && s.tau0_s <= o.max_interval_s, path,
                       "timestamps in " << unit << unit_origin << " give one sample every " << s.tau0_s << " s ("
                                        << 1.0 / s.tau0_s << " Hz), outside the plausible " << o.min_interval_s << " .. "
                                        << o.max_interval_s << " s: give the unit (--time-unit s|ms|us|ns) or the rate");
  const double tol = o.max_interval_deviation * mean_dt;
  for (auto [dt, at] : {std::pair{dt_min, dt_min_line}, std::pair{dt_max, dt_max_line}})
    PANOPTES_INPUT_CHECK(std::abs(dt - mean_dt) <= tol, path + ":" + std::to_string(at),
                         "sample interval " << dt * unit_s << " s deviates > " << 100 * o.max_interval_deviation
                                            << " % from the mean " << s.tau0_s
                                            << " s (gaps are not supported; resample or give the rate)");
  return s;
}

std::vector<double> ImuRecordFile::SecondsSinceOrigin() const {
  std::vector<double> t;
  t.reserve(samples.size());
  for (const auto& s : samples) t.push_back(rig::NsToSeconds(s.t_ns - time_origin_ns));
  return t;
}

std::vector<Eigen::Vector3d> ImuRecordFile::Triad(ImuTriad triad) const {
  std::vector<Eigen::Vector3d> v;
  v.reserve(samples.size());
  for (const auto& s : samples) v.push_back(triad == ImuTriad::kGyro ? s.gyro : s.accel);
  return v;
}

ImuRecordFile ReadImuRecord(const std::string& path, const ImuRecordOptions& o) {
  ImuRecordFile r;
  bool has_header_unit = false;
  TimeUnit header_unit = TimeUnit::kSeconds;
  size_t expected_rows = 0;
  int columns = 0;
  TimeColumn time;
  std::vector<double> t_file;  // timestamps in the file's unit (exact integers kept below)
  std::vector<int64_t> t_int;
  bool all_int = true;
  // Columns 0..6: a 4-column file fills 0..3 and leaves the rest empty.
  ScanColumns(path, {0, 1, 2, 3, 4, 5, 6}, 4, &columns, &has_header_unit, &header_unit, &expected_rows,
              [&](long lineno, const std::string_view* f, const int*) {
                const Where where{path, lineno};
                if (r.samples.empty()) {
                  PANOPTES_INPUT_CHECK(columns == 4 || columns == 7, path,
                                       "expected 4 columns 't x y z' or EuRoC's 7 't w_xyz a_xyz', got " << columns);
                  r.euroc = columns == 7;
                  r.samples.reserve(expected_rows);
                }
                time.Add(f[0], where);
                const auto as_int = ParseInt64(f[0]);
                const bool is_int = as_int.has_value();
                const int64_t ti = as_int.value_or(0);
                all_int &= is_int;
                t_int.push_back(ti);
                t_file.push_back(is_int ? double(ti) : ParseNumber(f[0], where));
                rig::ImuSample s;
                Eigen::Vector3d v[2];
                for (int k = 0; k < (r.euroc ? 2 : 1); ++k)
                  for (int i = 0; i < 3; ++i) {
                    v[k][i] = ParseNumber(f[1 + 3 * k + i], where);
                    PANOPTES_INPUT_CHECK(std::isfinite(v[k][i]), where.str(), "column " << 1 + 3 * k + i << " is not a finite number");
                  }
                if (r.euroc) {
                  s.gyro = v[0];
                  s.accel = v[1];
                } else if (o.triad == ImuTriad::kGyro) {
                  s.gyro = v[0];
                } else {
                  s.accel = v[0];
                }
                r.samples.push_back(s);
              });
  PANOPTES_INPUT_CHECK(r.samples.size() >= 3, path, "needs >= 3 samples, got " << r.samples.size());
  r.time_unit = o.has_time_unit ? o.time_unit : has_header_unit ? header_unit : TimeUnit::kSeconds;
  r.time_unit_from_header = !o.has_time_unit && has_header_unit;
  // To int64 ns: integers in ns exactly, others scaled (rounded to the ns).
  const double unit_ns = SecondsPer(r.time_unit) * 1e9;
  for (size_t i = 0; i < r.samples.size(); ++i) {
    const bool exact = all_int && r.time_unit == TimeUnit::kNanoseconds;
    const double ns = t_file[i] * unit_ns;
    PANOPTES_INPUT_CHECK(exact || std::abs(ns) < 9.2e18, path, "timestamp " << t_file[i] << " overflows the ns clock");
    r.samples[i].t_ns = exact ? t_int[i] : int64_t(std::llround(ns));
  }
  const double mean_dt_s = rig::NsToSeconds(r.samples.back().t_ns - r.samples.front().t_ns) / double(r.samples.size() - 1);
  PANOPTES_INPUT_CHECK(mean_dt_s >= 1e-6 && mean_dt_s <= 60, path,
                       "timestamps in " << TimeUnitName(r.time_unit)
                                        << (r.time_unit_from_header ? " (the header's unit)" : o.has_time_unit ? "" : " (assumed)")
                                        << " give one sample every " << mean_dt_s
                                        << " s, implausible for an IMU: give the unit (--time-unit s|ms|us|ns)");
  if (std::abs(rig::NsToSeconds(r.samples.front().t_ns)) > 1e6) r.time_origin_ns = r.samples.front().t_ns;
  return r;
}

std::vector<imu::RotationSegment> ReadRotationSegments(const std::string& path, double t_first_s, double t_last_s) {
  std::vector<imu::RotationSegment> segs;
  const auto rows = ReadNumericColumns(path);
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const std::string where = path + ": segment " + std::to_string(i + 1);
    PANOPTES_INPUT_CHECK(r.size() == 4, where, "needs 4 columns 't0 t1 axis sign', got " << r.size());
    for (double v : r) PANOPTES_INPUT_CHECK(std::isfinite(v), where, "holds a non-finite number");
    PANOPTES_INPUT_CHECK(r[0] < r[1], where, "t0 " << r[0] << " s is not before t1 " << r[1] << " s");
    PANOPTES_INPUT_CHECK(r[0] >= t_first_s && r[1] <= t_last_s, where,
                         "[" << r[0] << ", " << r[1] << "] s is outside the recording [" << t_first_s << ", " << t_last_s
                             << "] s");
    PANOPTES_INPUT_CHECK(r[2] == 0 || r[2] == 1 || r[2] == 2, where, "axis " << r[2] << " is not 0, 1 or 2");
    PANOPTES_INPUT_CHECK(r[3] == 1 || r[3] == -1, where, "sign " << r[3] << " is not +1 or -1");
    segs.push_back({r[0], r[1], int(r[2]), int(r[3])});
  }
  return segs;
}

}  // namespace panoptes::io
