// A binary adaptive range coder: the entropy coder of packed atlases (ref/bundle/pack.h). Each
// bit is coded with an adaptive probability: the design of the LZMA format's range coder
// (Igor Pavlov's LZMA SDK, public domain; its specification, "lzma-specification.txt",
// section "The range decoder"), written here from that description so that the packed file
// format is fully specified in ref/bundle/README.md "Packed atlases" by integer operations
// alone (any implementation decodes the same bits).
//
//  - A probability is a 16-bit integer p in (0, kRangeProbOne): the chance of a 0 bit times
//    kRangeProbOne (11 bits, as LZMA's). Every probability starts at kRangeProbOne / 2.
//  - Coding a bit: bound = (range >> kRangeProbBits) * p. A 0 takes [low, low + bound) and
//    p += (kRangeProbOne - p) >> kRangeAdapt; a 1 takes the rest and p -= p >> kRangeAdapt.
//    While range < 2^24 the top byte is shifted out (range <<= 8).
//  - The encoder's output starts with a 0 byte (LZMA's cache byte); finish() flushes 5 bytes.
//    The decoder reads 5 bytes to start (code = their big-endian value) and one byte per
//    shift; reading past the end of the payload is an error (RangeDecoder::overrun).
#pragma once

#include <cstdint>
#include <string>

namespace lfm {

inline constexpr int kRangeProbBits = 11;
inline constexpr std::uint32_t kRangeProbOne = 1u << kRangeProbBits;
// Adaptation shift: LZMA's kNumMoveBits is 5; 4 adapts faster and coded the bunny's packed
// atlases smaller (their statistics change across an atlas, block by block and tile by tile).
inline constexpr int kRangeAdapt = 4;
inline constexpr std::uint32_t kRangeTop = 1u << 24;

struct RangeProb {
  std::uint16_t p = kRangeProbOne / 2;
};

class RangeEncoder {
 public:
  void bit(RangeProb& prob, int b) {
    const std::uint32_t bound = (range_ >> kRangeProbBits) * prob.p;
    if (b == 0) {
      range_ = bound;
      prob.p = static_cast<std::uint16_t>(prob.p + ((kRangeProbOne - prob.p) >> kRangeAdapt));
    } else {
      low_ += bound;
      range_ -= bound;
      prob.p = static_cast<std::uint16_t>(prob.p - (prob.p >> kRangeAdapt));
    }
    while (range_ < kRangeTop) {
      range_ <<= 8;
      shift_low();
    }
  }
  // The coded bytes; the encoder is done.
  std::string finish() {
    for (int i = 0; i < 5; ++i) shift_low();
    return std::move(out_);
  }

 private:
  void shift_low() {
    if (static_cast<std::uint32_t>(low_) < 0xFF000000u || (low_ >> 32) != 0) {
      const auto carry = static_cast<std::uint8_t>(low_ >> 32);
      std::uint8_t b = cache_;
      do {
        out_.push_back(static_cast<char>(static_cast<std::uint8_t>(b + carry)));
        b = 0xFF;
      } while (--pending_ != 0);
      cache_ = static_cast<std::uint8_t>(low_ >> 24);
    }
    ++pending_;
    low_ = (low_ & 0x00FFFFFFu) << 8;
  }
  std::uint64_t low_ = 0;
  std::uint32_t range_ = 0xFFFFFFFFu;
  std::uint8_t cache_ = 0;
  std::uint64_t pending_ = 1;
  std::string out_;
};

class RangeDecoder {
 public:
  RangeDecoder(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {
    for (int i = 0; i < 5; ++i) code_ = (code_ << 8) | next();
  }
  int bit(RangeProb& prob) {
    const std::uint32_t bound = (range_ >> kRangeProbBits) * prob.p;
    int b;
    if (code_ < bound) {
      range_ = bound;
      prob.p = static_cast<std::uint16_t>(prob.p + ((kRangeProbOne - prob.p) >> kRangeAdapt));
      b = 0;
    } else {
      code_ -= bound;
      range_ -= bound;
      prob.p = static_cast<std::uint16_t>(prob.p - (prob.p >> kRangeAdapt));
      b = 1;
    }
    while (range_ < kRangeTop) {
      range_ <<= 8;
      code_ = (code_ << 8) | next();
    }
    return b;
  }
  // True when the decoder needed bytes beyond the payload (a truncated or damaged file).
  bool overrun() const { return overrun_; }

 private:
  std::uint32_t next() {
    if (pos_ < size_) return data_[pos_++];
    overrun_ = true;
    return 0;
  }
  const std::uint8_t* data_;
  std::size_t size_, pos_ = 0;
  std::uint32_t code_ = 0, range_ = 0xFFFFFFFFu;
  bool overrun_ = false;
};

}  // namespace lfm
