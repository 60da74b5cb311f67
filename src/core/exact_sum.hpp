// An exact sum of doubles: the same bits whatever the order of the terms and however they are
// split into partial sums, the foundation of global sums that give the same answer on any number
// of threads or MPI ranks (docs/PARALLEL.md). Every finite double is an integer multiple of
// 2^-1074 below 2^1024, so the sum of any number of them is an integer in those units: it is
// accumulated exactly, as a fixed-point integer in 32-bit digits held in signed 64-bit words
// (a long accumulator in the manner of Kulisch), and rounded once, to nearest with ties to even,
// when it is read. Adding two accumulators is adding integers, which is associative: partial
// sums may be merged in any grouping. Pure, allocation free, header only.
#pragma once

#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>

namespace satdem {

class ExactSum {
 public:
  /// 32-bit digits from 2^-1074 up: 1074 + 1024 bits of range and 64 bits of headroom above
  /// DBL_MAX (a sum of up to 2^64 terms of DBL_MAX does not overflow the accumulator).
  static constexpr int kDigitBits = 32;
  static constexpr int kDigits = (1074 + 1024 + 64 + kDigitBits - 1) / kDigitBits;
  /// Adds between normalisations: an add puts below 2^32 into one word and below 2^53 into the
  /// next (the mantissa's upper part, not split further: two words per add, not three), so
  /// 1023 adds keep every word below 2^63 in magnitude.
  static constexpr std::uint32_t kAddsBeforeNormalise = 1023;

  ExactSum() = default;

  /// Adds x. Infinities and NaN are remembered apart (IEEE's rules: +inf + -inf is NaN).
  /// Branch free but for those (a term of +-0 adds zeros).
  void add(double x) {
    std::uint64_t bits;
    std::memcpy(&bits, &x, sizeof bits);
    const int biased = static_cast<int>((bits >> 52) & 0x7ff);
    if (biased == 0x7ff) [[unlikely]] {  // inf or NaN
      if ((bits & ((std::uint64_t{1} << 52) - 1)) != 0)
        nan_ = true;
      else if (bits >> 63)
        neg_inf_ = true;
      else
        pos_inf_ = true;
      return;
    }
    // x = mantissa * 2^(shift - 1074): normal numbers have the hidden bit and exponent
    // biased - 1 above a subnormal's
    const std::uint64_t normal = biased != 0 ? 1 : 0;
    const std::uint64_t mantissa = (bits & ((std::uint64_t{1} << 52) - 1)) | (normal << 52);
    const int shift = biased - static_cast<int>(normal);
    const int digit = shift / kDigitBits;
    const int within = shift % kDigitBits;
    // mantissa << within, 84 bits at most: its low 32 bits into one word (the shifted word's bits
    // past 64 do not matter to them), the rest (below 2^53) into the next
    constexpr std::uint64_t kMask = (std::uint64_t{1} << kDigitBits) - 1;
    const auto low = static_cast<std::int64_t>((mantissa << within) & kMask);
    const auto high = static_cast<std::int64_t>((mantissa >> 1) >> (kDigitBits - 1 - within));
    // the sign without a branch: (v ^ s) - s is v for s = 0 and -v for s = -1
    const std::int64_t sign = -static_cast<std::int64_t>(bits >> 63);
    digits_[digit] += (low ^ sign) - sign;
    digits_[digit + 1] += (high ^ sign) - sign;
    if (++adds_ >= kAddsBeforeNormalise) [[unlikely]]
      normalise();
  }

  /// Adds another accumulator's sum (exact: an integer addition).
  ExactSum& operator+=(const ExactSum& o) {
    ExactSum other = o;
    other.normalise();
    normalise();
    for (int i = 0; i < kDigits; ++i) digits_[i] += other.digits_[i];
    nan_ = nan_ || o.nan_;
    pos_inf_ = pos_inf_ || o.pos_inf_;
    neg_inf_ = neg_inf_ || o.neg_inf_;
    adds_ = 1;  // both were normalised: every word below 2^33 in magnitude, room for 1022 adds
    return *this;
  }

  /// The exact sum rounded to the nearest double (ties to even); +-inf past DBL_MAX.
  double value() const {
    if (nan_ || (pos_inf_ && neg_inf_)) return std::numeric_limits<double>::quiet_NaN();
    if (pos_inf_) return std::numeric_limits<double>::infinity();
    if (neg_inf_) return -std::numeric_limits<double>::infinity();
    ExactSum s = *this;
    s.normalise();
    // after normalise() every digit is in [0, 2^32) but the top word, which carries the sign
    const bool negative = s.digits_[kDigits - 1] < 0;
    if (negative) s.negate();
    // the magnitude, digits in [0, 2^32); its highest set bit
    int top = kDigits - 1;
    while (top >= 0 && s.digits_[top] == 0) --top;
    if (top < 0) return 0.0;
    const auto bit_of = [&](int b) -> std::uint64_t {  // bit b of the magnitude (b >= 0)
      return (static_cast<std::uint64_t>(s.digits_[b / kDigitBits]) >> (b % kDigitBits)) & 1u;
    };
    const int high =
        top * kDigitBits + (63 - std::countl_zero(static_cast<std::uint64_t>(s.digits_[top])));
    double magnitude;
    if (high < 53) {
      // below 2^53 units of 2^-1074: exactly a subnormal or a small normal number
      std::uint64_t m = 0;
      for (int b = high; b >= 0; --b) m = (m << 1) | bit_of(b);
      magnitude = std::ldexp(static_cast<double>(m), -1074);
    } else {
      // 53 bits from the highest, then round to nearest, ties to even, on the bits below
      std::uint64_t m = 0;
      for (int b = high; b > high - 53; --b) m = (m << 1) | bit_of(b);
      const int low = high - 53;  // the first bit below the kept ones
      const bool guard = bit_of(low) != 0;
      bool sticky = false;
      for (int b = low - 1; b >= 0 && !sticky; --b) {
        if (b % kDigitBits == kDigitBits - 1 && s.digits_[b / kDigitBits] == 0) {
          b -= kDigitBits - 1;  // a whole zero digit
          continue;
        }
        sticky = bit_of(b) != 0;
      }
      if (guard && (sticky || (m & 1u))) ++m;  // m may reach 2^53: still exact as a double
      magnitude = std::ldexp(static_cast<double>(m), low + 1 - 1074);
    }
    return negative ? -magnitude : magnitude;
  }

  /// The number of words of words(): the digits, then how many NaN, +inf and -inf were added
  /// (0 or 1 each here; a word-wise sum of several accumulators counts them).
  static constexpr int kWords = kDigits + 3;
  using Words = std::array<std::int64_t, kWords>;

  /// The accumulator as words, for a reduction across processes: summing the words of several
  /// accumulators as integers (MPI_SUM on MPI_INT64_T) and reading the sum with from_words() gives
  /// their exact sum. Written normalised: every digit word in [0, 2^32) but the top one.
  Words words() const {
    ExactSum s = *this;
    s.normalise();
    Words w{};
    for (int i = 0; i < kDigits; ++i) w[i] = s.digits_[i];
    w[kDigits] = nan_ ? 1 : 0;
    w[kDigits + 1] = pos_inf_ ? 1 : 0;
    w[kDigits + 2] = neg_inf_ ? 1 : 0;
    return w;
  }
  /// The accumulator of words(), or of a word-wise sum of at most 2^28 of them.
  static ExactSum from_words(const Words& w) {
    ExactSum s;
    for (int i = 0; i < kDigits; ++i) s.digits_[i] = w[i];
    s.nan_ = w[kDigits] != 0;
    s.pos_inf_ = w[kDigits + 1] != 0;
    s.neg_inf_ = w[kDigits + 2] != 0;
    s.normalise();
    return s;
  }

 private:
  /// Carries every digit into [0, 2^32) but the top word, which takes the sign (two's
  /// complement of the whole number in base 2^32). The value does not change.
  void normalise() {
    std::int64_t carry = 0;
    for (int i = 0; i < kDigits - 1; ++i) {
      const std::int64_t v = digits_[i] + carry;
      carry = v >> kDigitBits;  // arithmetic shift: floor division by 2^32
      digits_[i] = v - carry * (std::int64_t{1} << kDigitBits);
    }
    digits_[kDigits - 1] += carry;
    adds_ = 0;
  }
  /// The negative of a normalised accumulator, normalised.
  void negate() {
    for (auto& d : digits_) d = -d;
    normalise();
  }

  std::array<std::int64_t, kDigits> digits_{};
  std::uint32_t adds_ = 0;
  bool nan_ = false, pos_inf_ = false, neg_inf_ = false;
};

}  // namespace satdem
