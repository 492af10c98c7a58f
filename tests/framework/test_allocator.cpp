// The executables' allocator (cmake option PILEGRASP_MIMALLOC): linking mimalloc helps only if
// its malloc is the one every thread and every library of the process calls.
#include <catch2/catch.hpp>

#include <pilegrasp/algorithms.hpp>

#include <tbb/parallel_for.h>

#include <array>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#if defined(PILEGRASP_WITH_MIMALLOC)
#include <mimalloc.h>

TEST_CASE("allocator: mimalloc serves malloc, new and the libraries' blocks on every thread") {
  void* block = std::malloc(100);
  CHECK(mi_is_in_heap_region(block));
  std::free(block);
  const auto owned = std::make_unique<std::array<char, 300>>();
  CHECK(mi_is_in_heap_region(owned.get()));
  // Strings built on the thread pool, as the filters' reasons are.
  std::vector<std::string> reasons(8);
  tbb::parallel_for(std::size_t{0}, reasons.size(), [&](std::size_t i) { reasons[i] = std::string(80, static_cast<char>('a' + i)); });
  for (const std::string& r : reasons) CHECK(mi_is_in_heap_region(r.data()));
  // A block the framework library allocated (a reason longer than the short-string buffer).
  const std::string reason = pilegrasp::check_wrench_input(pilegrasp::GraspWrenchInput{});
  REQUIRE(reason.size() > 15);
  CHECK(mi_is_in_heap_region(reason.data()));
  // And one from outside its heap is told apart (the check can fail).
  static char not_allocated[64];
  CHECK_FALSE(mi_is_in_heap_region(not_allocated));
}
#else
TEST_CASE("allocator: built without PILEGRASP_MIMALLOC") {
  WARN("PILEGRASP_MIMALLOC is off (or a sanitizer build): the C library's malloc serves the process");
}
#endif
