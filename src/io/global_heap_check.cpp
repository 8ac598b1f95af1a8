#include "io/global_heap_check.hpp"

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <string_view>

namespace bipedmc {

std::vector<std::string> global_heap_damage(const std::string& path) {
  std::vector<std::string> found;
  std::ifstream in(path, std::ios::binary);
  in.seekg(0, std::ios::end);
  const auto file_size = static_cast<std::uint64_t>(std::max<std::streamoff>(in.tellg(), 0));
  const auto read_at = [&](std::uint64_t at, std::size_t n) {
    std::vector<char> buf(n);
    in.clear();
    in.seekg(static_cast<std::streamoff>(at));
    in.read(buf.data(), static_cast<std::streamsize>(n));
    buf.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
    return buf;
  };
  const auto u64 = [](const char* p) {
    std::uint64_t v = 0;
    for (int k = 7; k >= 0; --k)
      v = (v << 8) | static_cast<unsigned char>(p[k]);
    return v;
  };
  const auto u16 = [](const char* p) {
    return static_cast<unsigned>(static_cast<unsigned char>(p[0])) |
           static_cast<unsigned>(static_cast<unsigned char>(p[1])) << 8;
  };
  // The collection at `at`, walked object by object.
  const auto check_collection = [&](std::uint64_t at) {
    const std::vector<char> head = read_at(at, 16);
    if (head.size() < 16) return;
    const std::uint64_t size = u64(head.data() + 8);
    if (size < 16 || size > file_size - at || size > (std::uint64_t{1} << 26)) {
      found.push_back("global heap collection at byte " + std::to_string(at) + ": size " +
                      std::to_string(size) + " does not fit the file (damaged)");
      return;
    }
    const std::vector<char> c = read_at(at, static_cast<std::size_t>(size));
    const std::size_t end = c.size();
    std::size_t p = 16;
    bool ok = end == size;
    while (ok && p < end) {
      if (p + 16 > end) { // too small for an object header: free space
        p = end;
        break;
      }
      const unsigned idx = u16(c.data() + p);
      const std::uint64_t obj = u64(c.data() + p + 8);
      const std::uint64_t need = idx > 0 ? 16 + ((obj + 7) / 8) * 8 : obj;
      if (need == 0 || obj > end || need > end - p)
        ok = false;
      else
        p += static_cast<std::size_t>(need);
    }
    if (!ok || p != end)
      found.push_back("global heap collection at byte " + std::to_string(at) +
                      " (the text of string attributes): an object does not fit it (damaged)");
  };
  // The file in blocks of 8 MB (memory flat in its size), each overlapping the next by the
  // signature's length.
  const std::string signature("GCOL\x01", 5);
  const std::size_t block = 8u << 20;
  for (std::uint64_t first = 0; first < file_size; first += block) {
    const std::vector<char> buf = read_at(first, block + signature.size() - 1);
    const std::string_view view(buf.data(), buf.size());
    for (std::size_t at = 0; (at = view.find(signature, at)) != std::string_view::npos; ++at)
      if (at < block) check_collection(first + at);
  }
  return found;
}

} // namespace bipedmc
