#pragma once
// Private to engine/index/: the union of the face lists of the leaves a tile's shaft meets. A
// face listed by several leaves (octree leaves overlap in faces, BVH spatial splits repeat them)
// must come out once, and the query's contract is ascending order; a bitmap over all faces gives
// both, and clearing only the words that were touched keeps it cheap to reuse per tile.
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace vf::detail {

class FaceSet {
 public:
  // Sizes the bitmap for faceCount faces; the set must be empty (it is after drainInto).
  void prepare(std::size_t faceCount) {
    bits_.resize((faceCount + 63) / 64, 0);
    lowWord_ = bits_.size();
    highWord_ = 0;
  }

  void insert(int32_t face) {
    const auto f = static_cast<std::size_t>(face);
    bits_[f >> 6] |= uint64_t{1} << (f & 63);
    lowWord_ = std::min(lowWord_, f >> 6);
    highWord_ = std::max(highWord_, f >> 6);
  }

  // Appends the faces in ascending order and empties the set.
  void drainInto(std::vector<int32_t>& faces) {
    for (std::size_t w = lowWord_; w <= highWord_ && w < bits_.size(); ++w) {
      uint64_t word = bits_[w];
      bits_[w] = 0;
      while (word != 0) {
        faces.push_back(
            static_cast<int32_t>(w * 64 + static_cast<std::size_t>(std::countr_zero(word))));
        word &= word - 1;
      }
    }
    lowWord_ = bits_.size();
    highWord_ = 0;
  }

 private:
  std::vector<uint64_t> bits_;
  std::size_t lowWord_ = 0, highWord_ = 0;
};

}  // namespace vf::detail
