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

namespace panoptes::io {

std::vector<std::vector<double>> ReadNumericColumns(const std::string& path) {
  std::ifstream in(path);
  PANOPTES_INPUT_CHECK(in.good(), path, "cannot open file");
  std::vector<std::vector<double>> rows;
  std::string line;
  for (long lineno = 1; std::getline(in, line); ++lineno) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::vector<double> row;
    const char* p = line.c_str();
    while (*p) {
      while (*p == ' ' || *p == '\t' || *p == ',' || *p == '\r' || *p == ';') ++p;
      if (!*p) break;
      char* end = nullptr;
      const double v = std::strtod(p, &end);
      if (end == p) {
        // A header row of names (e.g. EuRoC's "#timestamp [ns],w_RS_S_x ...") is allowed first.
        PANOPTES_INPUT_CHECK(rows.empty() && row.empty(), path + ":" + std::to_string(lineno),
                             "'" << std::string(p).substr(0, 20) << "' is not a number");
        row.clear();
        break;
      }
      row.push_back(v);
      p = end;
    }
    if (row.empty()) continue;
    PANOPTES_INPUT_CHECK(rows.empty() || row.size() == rows[0].size(), path + ":" + std::to_string(lineno),
                         "has " << row.size() << " columns, the first row has " << rows[0].size());
    rows.push_back(std::move(row));
  }
  PANOPTES_INPUT_CHECK(!rows.empty(), path, "holds no numeric rows");
  return rows;
}

void ReadTriadRecord(const std::string& path, const std::string& layout, std::vector<double>* t_s,
                     std::vector<Eigen::Vector3d>* xyz) {
  const auto rows = ReadNumericColumns(path);
  PANOPTES_INPUT_CHECK(rows[0].size() == 4, path, "expected 4 columns '" << layout << "', got " << rows[0].size());
  t_s->clear();
  xyz->clear();
  for (const auto& r : rows) {
    t_s->push_back(r[0]);
    xyz->emplace_back(r[1], r[2], r[3]);
  }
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

// Field separators: space, tab, comma, semicolon, carriage return (a table: this is the inner loop).
constexpr std::array<bool, 256> kSeparator = [] {
  std::array<bool, 256> t{};
  for (unsigned char c : {' ', '\t', ',', ';', '\r'}) t[c] = true;
  return t;
}();
inline bool IsSeparator(char c) { return kSeparator[static_cast<unsigned char>(c)]; }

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

// Streams lines of a file through a fixed buffer (no line is copied unless it straddles two reads).
class LineReader {
 public:
  explicit LineReader(std::FILE* f) : f_(f), buf_(size_t(1) << 22) {}
  bool Next(std::string_view* line) {
    for (;;) {
      const char* nl = static_cast<const char*>(std::memchr(buf_.data() + pos_, '\n', len_ - pos_));
      if (nl) {
        *line = std::string_view(buf_.data() + pos_, size_t(nl - (buf_.data() + pos_)));
        pos_ = size_t(nl - buf_.data()) + 1;
        return true;
      }
      if (eof_) {
        if (pos_ == len_) return false;
        *line = std::string_view(buf_.data() + pos_, len_ - pos_);
        pos_ = len_;
        return true;
      }
      std::memmove(buf_.data(), buf_.data() + pos_, len_ - pos_);
      len_ -= pos_;
      pos_ = 0;
      if (len_ == buf_.size()) buf_.resize(buf_.size() * 2);  // a line longer than the buffer
      const size_t got = std::fread(buf_.data() + len_, 1, buf_.size() - len_, f_);
      len_ += got;
      if (got == 0) eof_ = true;
    }
  }

 private:
  std::FILE* f_;
  std::vector<char> buf_;
  size_t pos_ = 0, len_ = 0;
  bool eof_ = false;
};

}  // namespace

UniformSeries ReadUniformSeries(const std::string& path, const UniformSeriesOptions& o) {
  std::string why;
  PANOPTES_CHECK(o.IsValid(&why));
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  PANOPTES_INPUT_CHECK(file != nullptr, path, "cannot open file");
  UniformSeries s;
  s.time_unit = o.time_unit;
  const bool timed = o.rate_hz <= 0;
  // Reserve from the file size and the length of the first data line (below), so the sample
  // vector is not reallocated (a reallocation would double the peak memory).
  std::fseek(file.get(), 0, SEEK_END);
  const long file_bytes = std::ftell(file.get());
  std::fseek(file.get(), 0, SEEK_SET);

  LineReader reader(file.get());
  std::string_view line;
  long lineno = 0;
  bool all_integer_times = true;
  bool comma_only = false;  // rows are plain comma-separated fields (set from the first data row)
  int64_t ti_first = 0, ti_prev = 0;
  double td_first = 0, td_prev = 0;
  double dt_min = 0, dt_max = 0;
  long dt_min_line = 0, dt_max_line = 0;
  while (reader.Next(&line)) {
    ++lineno;
    size_t p = 0;
    while (p < line.size() && (line[p] == ' ' || line[p] == '\t' || line[p] == '\r')) ++p;
    if (p == line.size()) continue;
    const auto where = [&] { return path + ":" + std::to_string(lineno); };
    if (line[p] == '#') {
      TimeUnit u;
      if (s.values.empty() && HeaderTimeUnit(line.substr(p + 1), &u) && !o.has_time_unit) {
        s.time_unit = u;
        s.time_unit_from_header = true;
      }
      continue;
    }
    // Locate the time and value fields of this row (and count its fields).
    const std::string_view body = line.substr(p);
    std::string_view time_tok, value_tok;
    int col = 0;
    if (comma_only) {
      // Fast path for comma-separated rows (EuRoC): fields between commas, counted vectorised.
      std::string_view l = body;
      if (!l.empty() && l.back() == '\r') l.remove_suffix(1);
      col = 1 + int(std::count(l.begin(), l.end(), ','));
      if (col == s.columns) {
        size_t start = 0;
        for (int k = 0; k <= s.value_column; ++k) {
          const size_t comma = l.find(',', start);
          const std::string_view field = l.substr(start, comma == std::string_view::npos ? l.npos : comma - start);
          if (k == 0) time_tok = field;
          if (k == s.value_column) value_tok = field;
          start = comma + 1;
        }
      }
    } else {
      const int value_col = s.columns ? s.value_column : o.value_column;  // -1: the last (first row)
      bool header = false;
      for (size_t c = 0;;) {
        while (c < body.size() && IsSeparator(body[c])) ++c;
        if (c == body.size()) break;
        size_t e = c;
        while (e < body.size() && !IsSeparator(body[e])) ++e;
        const std::string_view tok = body.substr(c, e - c);
        if (s.columns == 0) {
          // The first data row is checked in full; a row of names before it is a header.
          double v;
          const auto r = std::from_chars(tok.data(), tok.data() + tok.size(), v);
          if (r.ec != std::errc() || r.ptr != tok.data() + tok.size()) {
            PANOPTES_INPUT_CHECK(col == 0 && s.values.empty(), where(),
                                 "'" << tok.substr(0, 20) << "' is not a number");
            header = true;
            break;
          }
        }
        if (col == 0) time_tok = tok;
        if (col == value_col || value_col < 0) value_tok = tok;
        ++col;
        c = e;
      }
      if (header) {
        TimeUnit u;
        if (HeaderTimeUnit(body, &u) && !o.has_time_unit) {
          s.time_unit = u;
          s.time_unit_from_header = true;
        }
        continue;
      }
    }
    if (col == 0) continue;
    if (s.columns == 0) {
      s.columns = col;
      s.value_column = o.value_column < 0 ? col - 1 : o.value_column;
      PANOPTES_INPUT_CHECK(s.value_column < col, path,
                           "column " << s.value_column << " does not exist (" << col << " columns)");
      PANOPTES_INPUT_CHECK(!timed || (col >= 2 && s.value_column != 0), path,
                           "without a sample rate, column 0 must hold timestamps and the data another column");
      if (file_bytes > 0) s.values.reserve(size_t(double(file_bytes) / double(line.size() + 1) * 1.05) + 16);
      comma_only = body.find_first_of(" \t;") == std::string_view::npos && col > 1;
    }
    PANOPTES_INPUT_CHECK(col == s.columns, where(), "has " << col << " columns, the first row has " << s.columns);
    double value = 0;
    {
      const auto r = std::from_chars(value_tok.data(), value_tok.data() + value_tok.size(), value);
      PANOPTES_INPUT_CHECK(r.ec == std::errc() && r.ptr == value_tok.data() + value_tok.size(), where(),
                           "'" << value_tok.substr(0, 20) << "' is not a number");
      PANOPTES_INPUT_CHECK(std::isfinite(value), where(), "column " << s.value_column << " is not a finite number");
    }
    if (timed) {
      // Integer timestamps (EuRoC's ns) exactly, beyond double's 2^53; a decimal one as a double.
      int64_t t_int = 0;
      double t_double = 0;
      const char* tb = time_tok.data();
      const char* te = tb + time_tok.size();
      const auto ri = std::from_chars(tb, te, t_int);
      const bool t_is_int = ri.ec == std::errc() && ri.ptr == te;
      if (t_is_int) {
        t_double = double(t_int);
      } else {
        const auto rd = std::from_chars(tb, te, t_double);
        PANOPTES_INPUT_CHECK(rd.ec == std::errc() && rd.ptr == te, where(),
                             "'" << time_tok.substr(0, 20) << "' is not a number");
      }
      PANOPTES_INPUT_CHECK(std::isfinite(t_double), where(), "timestamp is not a finite number");
      all_integer_times &= t_is_int;
      if (s.values.empty()) {
        ti_first = ti_prev = t_int;
        td_first = td_prev = t_double;
      } else {
        const double dt = all_integer_times ? double(t_int - ti_prev) : t_double - td_prev;
        PANOPTES_INPUT_CHECK(dt > 0, where(), "timestamps not strictly increasing (" << (all_integer_times ? double(ti_prev) : td_prev)
                                                 << " then " << (all_integer_times ? double(t_int) : t_double) << ")");
        if (s.values.size() == 1 || dt < dt_min) { dt_min = dt; dt_min_line = lineno; }
        if (s.values.size() == 1 || dt > dt_max) { dt_max = dt; dt_max_line = lineno; }
      }
      ti_prev = t_int;
      td_prev = t_double;
    }
    s.values.push_back(value);
  }
  PANOPTES_INPUT_CHECK(!s.values.empty(), path, "holds no numeric rows");
  if (!timed) {
    s.tau0_s = 1.0 / o.rate_hz;
    return s;
  }
  PANOPTES_INPUT_CHECK(s.values.size() >= 3, path, "needs at least 3 rows, got " << s.values.size());
  const double n = double(s.values.size() - 1);
  const double mean_dt = all_integer_times ? double(ti_prev - ti_first) / n : (td_prev - td_first) / n;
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

}  // namespace panoptes::io
