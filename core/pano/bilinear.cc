#include "core/pano/bilinear.h"

#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "core/common/error.h"

namespace panoptes::pano {
namespace {

// OpenCV's fixed point (imgwarp.cpp): a map entry m becomes X = round(32 m) (nearest, ties to
// even: cvRound), the pixel X >> 5 and the fraction f = X & 31.
// 8-bit frames: the weights of the four neighbours are (32 - fx)(32 - fy) 32, fx (32 - fy) 32,
// (32 - fx) fy 32 and fx fy 32, which sum to 2^15, and the sum rounds by (s + 2^14) >> 15. (At
// f = (0, 0) OpenCV's table holds (32767, 0, 0, 1), which moves an 8-bit sum by less than half
// of 2^15: the same result.) Written with the x weights first: s = ((p00 wx0 + p01 wx1) wy0 +
// (p10 wx0 + p11 wx1) wy1) 32, so the result is (s / 32 + 2^9) >> 10.
inline int Blend8(int p00, int p01, int p10, int p11, int fx, int fy) {
  return ((p00 * (32 - fx) + p01 * fx) * (32 - fy) + (p10 * (32 - fx) + p11 * fx) * fy + (1 << 9)) >> 10;
}
// 16-bit frames: float weights (1 - fx / 32)(1 - fy / 32) ... (exact), the sum in float from
// the upper left to the lower right, rounded to nearest (even) and saturated.
inline int Blend16(int p00, int p01, int p10, int p11, int fx, int fy) {
  const float wx1 = float(fx) / 32, wy1 = float(fy) / 32, wx0 = 1 - wx1, wy0 = 1 - wy1;
  const float s = float(p00) * (wy0 * wx0) + float(p01) * (wy0 * wx1) + float(p10) * (wy1 * wx0) + float(p11) * (wy1 * wx1);
  return std::clamp(int(std::lrint(s)), 0, 65535);
}

// Columns [k0, n) of one row, one pixel at a time (the reference and the vector loop's tail).
// Returns false when a seen entry lies outside the frame's interior.
template <class T, int C>
bool RowScalar(const cv::Mat& src, const float* mu, const float* mv, int k0, int n, bool zero_unseen, T* out) {
  const int last_x = src.cols - 2, last_y = src.rows - 2;
  for (int k = k0; k < n; ++k) {
    if (!(mu[k] >= 0 && mv[k] >= 0)) {
      if (zero_unseen) std::fill(out + size_t(k) * C, out + size_t(k + 1) * C, T(0));
      continue;
    }
    if (!(mu[k] <= float(last_x + 1) && mv[k] <= float(last_y + 1))) return false;
    const int X = int(std::lrint(mu[k] * 32.f)), Y = int(std::lrint(mv[k] * 32.f)), x = X >> 5, y = Y >> 5;
    if (x > last_x || y > last_y) return false;
    const T* a = src.ptr<T>(y) + size_t(x) * C;
    const T* b = src.ptr<T>(y + 1) + size_t(x) * C;
    for (int c = 0; c < C; ++c) {
      const int fx = X & 31, fy = Y & 31;
      out[size_t(k) * C + c] = T(sizeof(T) == 2 ? Blend16(a[c], a[C + c], b[c], b[C + c], fx, fy) : Blend8(a[c], a[C + c], b[c], b[C + c], fx, fy));
    }
  }
  return true;
}

// The vector loop: 8 columns at a time. Grey: each neighbour pair (p00, p01) and (p10, p11) one
// 32-bit load, as bits [lo, lo + w) and [hi, hi + w) of it, read within the frame's rows: 16-bit
// pairs at 2x; 8-bit grey's upper pair at x (bytes 0, 1; the next row exists) and its lower at
// x - 2 (bytes 2, 3; the previous row exists). BGR: BgrQuad.
struct Lanes {
  __m256i X, Y, seen;
};

__attribute__((target("avx2"))) inline Lanes LoadLanes(const float* mu, const float* mv) {
  const __m256 u = _mm256_loadu_ps(mu), v = _mm256_loadu_ps(mv), zero = _mm256_setzero_ps(), k32 = _mm256_set1_ps(32.f);
  const __m256i seen = _mm256_castps_si256(_mm256_and_ps(_mm256_cmp_ps(u, zero, _CMP_GE_OQ), _mm256_cmp_ps(v, zero, _CMP_GE_OQ)));
  // Unseen lanes read pixel (0, 0) (and sample nothing).
  return {_mm256_and_si256(_mm256_cvtps_epi32(_mm256_mul_ps(u, k32)), seen), _mm256_and_si256(_mm256_cvtps_epi32(_mm256_mul_ps(v, k32)), seen),
          seen};
}

// One channel's 8 samples (as 32-bit lanes) from its pairs' loads `top` and `bottom`: bits
// [lo, lo + w) and [hi, hi + w) of each, as Blend8 or Blend16.
template <int kWidth, int kTopLo, int kTopHi, int kBotLo, int kBotHi>
__attribute__((target("avx2"))) inline __m256i BlendLanes(__m256i top, __m256i bottom, __m256i fx, __m256i fy) {
  const __m256i mask = _mm256_set1_epi32((1 << kWidth) - 1);
  const __m256i p00 = _mm256_and_si256(_mm256_srli_epi32(top, kTopLo), mask), p01 = _mm256_and_si256(_mm256_srli_epi32(top, kTopHi), mask);
  const __m256i p10 = _mm256_and_si256(_mm256_srli_epi32(bottom, kBotLo), mask), p11 = _mm256_and_si256(_mm256_srli_epi32(bottom, kBotHi), mask);
  if constexpr (kWidth == 16) {
    const __m256 k32 = _mm256_set1_ps(1.f / 32), one = _mm256_set1_ps(1.f);
    const __m256 wx1 = _mm256_mul_ps(_mm256_cvtepi32_ps(fx), k32), wy1 = _mm256_mul_ps(_mm256_cvtepi32_ps(fy), k32);
    const __m256 wx0 = _mm256_sub_ps(one, wx1), wy0 = _mm256_sub_ps(one, wy1);
    __m256 s = _mm256_mul_ps(_mm256_cvtepi32_ps(p00), _mm256_mul_ps(wy0, wx0));
    s = _mm256_add_ps(s, _mm256_mul_ps(_mm256_cvtepi32_ps(p01), _mm256_mul_ps(wy0, wx1)));
    s = _mm256_add_ps(s, _mm256_mul_ps(_mm256_cvtepi32_ps(p10), _mm256_mul_ps(wy1, wx0)));
    s = _mm256_add_ps(s, _mm256_mul_ps(_mm256_cvtepi32_ps(p11), _mm256_mul_ps(wy1, wx1)));
    return _mm256_cvtps_epi32(s);  // saturated to 16 bits by the caller's pack
  } else {
    const __m256i k32 = _mm256_set1_epi32(32);
    const __m256i wx0 = _mm256_sub_epi32(k32, fx), wy0 = _mm256_sub_epi32(k32, fy);
    const __m256i t = _mm256_add_epi32(_mm256_mullo_epi32(p00, wx0), _mm256_mullo_epi32(p01, fx));
    const __m256i b = _mm256_add_epi32(_mm256_mullo_epi32(p10, wx0), _mm256_mullo_epi32(p11, fx));
    const __m256i s = _mm256_add_epi32(_mm256_mullo_epi32(t, wy0), _mm256_mullo_epi32(b, fy));
    return _mm256_srli_epi32(_mm256_add_epi32(s, _mm256_set1_epi32(1 << 9)), 10);
  }
}

// 8 lanes of 32-bit values in order as 16-bit, and as 8-bit in the low 8 bytes (saturated).
__attribute__((target("avx2"))) inline __m128i To16(__m256i x) {
  return _mm_packus_epi32(_mm256_castsi256_si128(x), _mm256_extracti128_si256(x, 1));
}
__attribute__((target("avx2"))) inline __m128i To8(__m256i x) { return _mm_packus_epi16(To16(x), To16(x)); }

// 4 BGR pixels into 12 bytes at o: each pixel's upper pair (p00, p01) one 8-byte load at 3x
// (bytes 0-5; the next row exists), its lower pair one at 3x - 2 on the next row (bytes 2-7; the
// row before exists); each pair of a channel weighted by x (maddubs), then the two rows by y
// (madd). at: the upper pairs' offsets; wx: wx0 | wx1 << 8; wy: wy0 | wy1 << 16.
// Loads at base + at[k] one by one: faster than AVX2's gathers on the processors measured
// (roi_bench's BM_SamplerRoi), and the same values.
__attribute__((target("avx2"))) inline __m256i Load4x64(const char* base, const int* at) {
  auto load = [&](int k) { return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(base + at[k])); };
  return _mm256_setr_m128i(_mm_unpacklo_epi64(load(0), load(1)), _mm_unpacklo_epi64(load(2), load(3)));
}
__attribute__((target("avx2"))) inline __m256i Load8x32(const char* base, const int* at) {
  auto load = [&](int k) {
    int v;
    std::memcpy(&v, base + at[k], 4);
    return v;
  };
  return _mm256_setr_epi32(load(0), load(1), load(2), load(3), load(4), load(5), load(6), load(7));
}
__attribute__((target("avx2"))) inline void BgrQuad(const char* base, int step, const int* at, __m128i wx, __m128i wy, uint8_t* o) {
  const __m256i top = Load4x64(base, at), bottom = Load4x64(base + step - 2, at);
  // Per 128-bit lane (two pixels a, b): (B0 B1 G0 G1 R0 R1) of a, then of b.
  const __m256i pairs_top = _mm256_setr_epi8(0, 3, 1, 4, 2, 5, 8, 11, 9, 12, 10, 13, -1, -1, -1, -1,  //
                                             0, 3, 1, 4, 2, 5, 8, 11, 9, 12, 10, 13, -1, -1, -1, -1);
  const __m256i pairs_bottom = _mm256_setr_epi8(2, 5, 3, 6, 4, 7, 10, 13, 11, 14, 12, 15, -1, -1, -1, -1,  //
                                                2, 5, 3, 6, 4, 7, 10, 13, 11, 14, 12, 15, -1, -1, -1, -1);
  const __m256i wx_pairs = _mm256_shuffle_epi8(_mm256_cvtepu32_epi64(wx), _mm256_setr_epi8(0, 1, 0, 1, 0, 1, 8, 9, 8, 9, 8, 9, -1, -1, -1, -1,  //
                                                                                           0, 1, 0, 1, 0, 1, 8, 9, 8, 9, 8, 9, -1, -1, -1, -1));
  const __m256i t = _mm256_maddubs_epi16(_mm256_shuffle_epi8(top, pairs_top), wx_pairs);        // (Ba Ga Ra Bb Gb Rb 0 0), <= 8160
  const __m256i b = _mm256_maddubs_epi16(_mm256_shuffle_epi8(bottom, pairs_bottom), wx_pairs);
  const __m256i wy64 = _mm256_cvtepu32_epi64(wy);  // (wy_a, 0, wy_b, 0) per lane
  const __m256i lo = _mm256_madd_epi16(_mm256_unpacklo_epi16(t, b), _mm256_shuffle_epi32(wy64, _MM_SHUFFLE(2, 0, 0, 0)));  // Ba Ga Ra Bb
  const __m256i hi = _mm256_madd_epi16(_mm256_unpackhi_epi16(t, b), _mm256_shuffle_epi32(wy64, _MM_SHUFFLE(2, 2, 2, 2)));  // Gb Rb - -
  const __m256i round = _mm256_set1_epi32(1 << 9);
  const __m256i v16 = _mm256_packs_epi32(_mm256_srli_epi32(_mm256_add_epi32(lo, round), 10), _mm256_srli_epi32(_mm256_add_epi32(hi, round), 10));
  const __m256i v8 = _mm256_packus_epi16(v16, _mm256_setzero_si256());  // per lane: a's BGR, b's BGR in bytes 0-5, then 0
  const __m128i bytes = _mm_or_si128(_mm256_castsi256_si128(v8), _mm_slli_si128(_mm256_extracti128_si256(v8, 1), 6));
  _mm_storel_epi64(reinterpret_cast<__m128i*>(o), bytes);
  const int tail = _mm_extract_epi32(bytes, 2);
  std::memcpy(o + 8, &tail, 4);
}

template <class T, int C>
__attribute__((target("avx2"))) bool RowAvx2(const cv::Mat& src, const float* mu, const float* mv, int n, bool zero_unseen, T* out) {
  const char* base = reinterpret_cast<const char*>(src.data);
  const int step = int(src.step[0]);
  const __m256i vstep = _mm256_set1_epi32(step), k31 = _mm256_set1_epi32(31);
  const __m256i last_x = _mm256_set1_epi32(src.cols - 2), last_y = _mm256_set1_epi32(src.rows - 2);
  int k = 0;
  for (; k + 8 <= n; k += 8) {
    const Lanes l = LoadLanes(mu + k, mv + k);
    const int seen = _mm256_movemask_ps(_mm256_castsi256_ps(l.seen));
    if (seen == 0) {
      if (zero_unseen) std::fill(out + size_t(k) * C, out + size_t(k + 8) * C, T(0));
      continue;
    }
    const __m256i x = _mm256_srai_epi32(l.X, 5), y = _mm256_srai_epi32(l.Y, 5), fx = _mm256_and_si256(l.X, k31), fy = _mm256_and_si256(l.Y, k31);
    // Within [0, last] as unsigned (an entry too large to convert gives INT_MIN): checked before
    // anything is read.
    const __m256i inside = _mm256_and_si256(_mm256_cmpeq_epi32(_mm256_max_epu32(x, last_x), last_x),
                                            _mm256_cmpeq_epi32(_mm256_max_epu32(y, last_y), last_y));
    if (_mm256_movemask_ps(_mm256_castsi256_ps(inside)) != 0xff) return false;
    const __m256i row = _mm256_mullo_epi32(y, vstep);
    if constexpr (sizeof(T) == 2) {  // 16-bit grey
      const __m256i at = _mm256_add_epi32(row, _mm256_slli_epi32(x, 1));
      alignas(32) int offsets[8];
      _mm256_store_si256(reinterpret_cast<__m256i*>(offsets), at);
      const __m256i top = Load8x32(base, offsets), bottom = Load8x32(base + step, offsets);
      const __m128i v = To16(BlendLanes<16, 0, 16, 0, 16>(top, bottom, fx, fy));
      T* o = out + k;
      const __m128i keep = zero_unseen ? _mm_setzero_si128() : _mm_loadu_si128(reinterpret_cast<const __m128i*>(o));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(o), _mm_blendv_epi8(keep, v, To16(_mm256_srli_epi32(l.seen, 16))));
    } else if constexpr (C == 1) {  // 8-bit grey
      const __m256i at = _mm256_add_epi32(row, x);
      alignas(32) int offsets[8];
      _mm256_store_si256(reinterpret_cast<__m256i*>(offsets), at);
      const __m256i top = Load8x32(base, offsets), bottom = Load8x32(base + step - 2, offsets);
      const __m128i v = To8(BlendLanes<8, 0, 8, 16, 24>(top, bottom, fx, fy));
      T* o = out + k;
      const __m128i keep = zero_unseen ? _mm_setzero_si128() : _mm_loadl_epi64(reinterpret_cast<const __m128i*>(o));
      _mm_storel_epi64(reinterpret_cast<__m128i*>(o), _mm_blendv_epi8(keep, v, To8(_mm256_srli_epi32(l.seen, 24))));
    } else {  // 8-bit BGR, 4 pixels at a time
      T* o = out + size_t(k) * 3;
      if (seen != 0xff) {  // some pixel sees nothing: one at a time (their entries checked above)
        const bool inside = RowScalar<T, C>(src, mu + k, mv + k, 0, 8, zero_unseen, o);
        PANOPTES_CHECK(inside);
        continue;
      }
      const __m256i at = _mm256_add_epi32(row, _mm256_add_epi32(x, _mm256_slli_epi32(x, 1)));
      const __m256i wx = _mm256_or_si256(_mm256_sub_epi32(_mm256_set1_epi32(32), fx), _mm256_slli_epi32(fx, 8));   // wx0 | wx1 << 8
      const __m256i wy = _mm256_or_si256(_mm256_sub_epi32(_mm256_set1_epi32(32), fy), _mm256_slli_epi32(fy, 16));  // wy0 | wy1 << 16
      alignas(32) int offsets[8];
      _mm256_store_si256(reinterpret_cast<__m256i*>(offsets), at);
      BgrQuad(base, step, offsets, _mm256_castsi256_si128(wx), _mm256_castsi256_si128(wy), o);
      BgrQuad(base, step, offsets + 4, _mm256_extracti128_si256(wx, 1), _mm256_extracti128_si256(wy, 1), o + 12);
    }
  }
  return RowScalar<T, C>(src, mu, mv, k, n, zero_unseen, out);
}

}  // namespace

bool RemapBilinearTakes(int type) { return type == CV_8UC1 || type == CV_8UC3 || type == CV_16UC1; }

void RemapBilinear(const cv::Mat& src, const cv::Mat& map_u, const cv::Mat& map_v, cv::Mat* dst, Unseen unseen, bool allow_vector) {
  PANOPTES_CHECK_MSG(RemapBilinearTakes(src.type()), "RemapBilinear takes 8-bit grey or BGR and 16-bit grey, not " << cv::typeToString(src.type()));
  PANOPTES_CHECK(map_u.type() == CV_32FC1 && map_v.type() == CV_32FC1 && map_u.size() == map_v.size());
  PANOPTES_CHECK(src.cols >= 2 && src.rows >= 2);
  dst->create(map_u.size(), src.type());
  // The loads' offsets are ints.
  static const bool avx2 = __builtin_cpu_supports("avx2");
  const bool vector = allow_vector && avx2 && double(src.step[0]) * src.rows < double(1 << 30);
  const bool z = unseen == Unseen::kZero;
  bool inside = true;
  for (int v = 0; v < map_u.rows && inside; ++v) {
    const float *mu = map_u.ptr<float>(v), *mv = map_v.ptr<float>(v);
    const int n = map_u.cols;
    switch (src.type()) {
      case CV_8UC1: inside = vector ? RowAvx2<uint8_t, 1>(src, mu, mv, n, z, dst->ptr<uint8_t>(v)) : RowScalar<uint8_t, 1>(src, mu, mv, 0, n, z, dst->ptr<uint8_t>(v)); break;
      case CV_8UC3: inside = vector ? RowAvx2<uint8_t, 3>(src, mu, mv, n, z, dst->ptr<uint8_t>(v)) : RowScalar<uint8_t, 3>(src, mu, mv, 0, n, z, dst->ptr<uint8_t>(v)); break;
      default: inside = vector ? RowAvx2<uint16_t, 1>(src, mu, mv, n, z, dst->ptr<uint16_t>(v)) : RowScalar<uint16_t, 1>(src, mu, mv, 0, n, z, dst->ptr<uint16_t>(v));
    }
  }
  PANOPTES_CHECK_MSG(inside, "RemapBilinear: a map entry lies outside the " << src.cols << "x" << src.rows << " frame's interior");
}

}  // namespace panoptes::pano
