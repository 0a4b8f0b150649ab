#include "dds/wheel_writers.hpp"

#include <string_view>

namespace ev4wd::dds {

std::uint32_t WheelWriters::wheels_of(dds_instance_handle_t publication) noexcept {
  for (std::size_t i = 0; i < count_; ++i) {
    if (cache_[i].first == publication) {
      return cache_[i].second;
    }
  }
  dds_builtintopic_endpoint_t* ep = dds_get_matched_publication_data(reader_, publication);
  if (ep == nullptr) {
    return 0;  // not (or no longer) matched: not cached, it may still match
  }
  static constexpr std::array<std::string_view, 4> kNames{"fl", "fr", "rl", "rr"};
  std::uint32_t mask = 0;
  uint32_t n = 0;
  char** names = nullptr;
  if (ep->qos != nullptr && dds_qget_partition(ep->qos, &n, &names)) {
    for (uint32_t i = 0; i < n; ++i) {
      for (std::size_t w = 0; w < kNames.size(); ++w) {
        mask |= names[i] != nullptr && kNames[w] == names[i] ? (1U << w) : 0U;
      }
      dds_free(names[i]);
    }
    dds_free(static_cast<void*>(names));
  }
  dds_builtintopic_free_endpoint(ep);
  const std::size_t slot = count_ < kCapacity ? count_++ : std::exchange(next_, (next_ + 1) % kCapacity);
  cache_[slot] = {publication, mask};
  return mask;
}

bool WheelWriters::speaks_for(dds_instance_handle_t publication, std::uint16_t wheel) noexcept {
  return wheel < 4 && ((wheels_of(publication) >> wheel) & 1U) != 0;
}

}  // namespace ev4wd::dds
