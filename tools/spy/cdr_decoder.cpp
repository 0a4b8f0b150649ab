// The decoder of serialized samples (XCDR1 and XCDR2, either byte order) over a type tree (xtypes.cpp) into JSON,
// and what reads its output: a field by its dotted path, the leaves flattened, bytes as hex.
#include "xtypes.hpp"

#include <fmt/format.h>

#include <bit>
#include <cstring>
#include <numeric>

namespace ev4wd::spy {

namespace {

/// Reads XCDR1 / XCDR2 (XTypes 1.3, 7.4.3 and 7.4.2): alignment to the primitive's size relative to the end of
/// the encapsulation header, at most 4 in XCDR2; DHEADERs before appendable and mutable structs and before
/// collections of non-primitive elements (XCDR2 only); EMHEADERs before mutable members.
class CdrReader {
 public:
  CdrReader(std::span<const std::uint8_t> payload, bool big_endian, int version)
      : data_(payload), swap_(big_endian != (std::endian::native == std::endian::big)), version_(version) {}

  [[nodiscard]] int version() const { return version_; }
  [[nodiscard]] std::size_t pos() const { return pos_; }
  void seek(std::size_t p, const std::string& what) {
    if (p > data_.size()) {
      throw CdrError(fmt::format("offset {}: {} ends past the sample ({} bytes)", pos_ + 4, what, data_.size() + 4));
    }
    pos_ = p;
  }

  void align(std::size_t n) {
    const std::size_t a = version_ == 2 ? std::min<std::size_t>(n, 4) : n;
    pos_ = (pos_ + a - 1) / a * a;
  }

  template <typename T>
  T get(const std::string& what) {
    align(sizeof(T));
    if (pos_ + sizeof(T) > data_.size()) {
      throw CdrError(fmt::format("offset {}: {} ({} bytes) past the end of the sample ({} bytes)", pos_ + 4, what,
                                 sizeof(T), data_.size() + 4));
    }
    std::array<std::uint8_t, sizeof(T)> b{};
    std::memcpy(b.data(), data_.data() + pos_, sizeof(T));
    if (swap_) {
      std::reverse(b.begin(), b.end());
    }
    pos_ += sizeof(T);
    T v;
    std::memcpy(&v, b.data(), sizeof(T));
    return v;
  }

  std::string bytes(std::size_t n, const std::string& what) {
    if (pos_ + n > data_.size()) {
      throw CdrError(fmt::format("offset {}: {} ({} bytes) past the end of the sample", pos_ + 4, what, n));
    }
    std::string s(reinterpret_cast<const char*>(data_.data() + pos_), n);
    pos_ += n;
    return s;
  }

 private:
  std::span<const std::uint8_t> data_;
  bool swap_;
  int version_;
  std::size_t pos_ = 0;
};

Sample read_value(CdrReader& r, const TypeNode& t, const std::string& path, int depth);

std::int64_t read_enum_raw(CdrReader& r, const TypeNode& t, const std::string& path) {
  if (t.bit_bound <= 8) {
    return r.get<std::uint8_t>(path);
  }
  if (t.bit_bound <= 16) {
    return r.get<std::uint16_t>(path);
  }
  if (t.bit_bound <= 32 || t.kind == TypeNode::Kind::kEnum) {
    return r.get<std::uint32_t>(path);
  }
  return static_cast<std::int64_t>(r.get<std::uint64_t>(path));
}

Sample read_elements(CdrReader& r, const TypeNode& elem, std::uint64_t n, const std::string& path, int depth) {
  Sample a = Sample::array();
  for (std::uint64_t i = 0; i < n; ++i) {
    a.push_back(read_value(r, elem, fmt::format("{}[{}]", path, i), depth + 1));
  }
  return a;
}

/// An array of `dims` (row-major) as nested JSON arrays.
Sample read_array(CdrReader& r, const TypeNode& elem, std::span<const std::uint32_t> dims, const std::string& path,
                  int depth) {
  if (dims.size() == 1) {
    return read_elements(r, elem, dims[0], path, depth);
  }
  Sample a = Sample::array();
  for (std::uint32_t i = 0; i < dims[0]; ++i) {
    a.push_back(read_array(r, elem, dims.subspan(1), fmt::format("{}[{}]", path, i), depth + 1));
  }
  return a;
}

Sample read_struct(CdrReader& r, const TypeNode& t, const std::string& path, int depth) {
  using E = TypeNode::Extensibility;
  Sample o = Sample::object();
  auto member_path = [&](const MemberNode& m) { return path.empty() ? m.name : path + "." + m.name; };
  if (t.extensibility == E::kMutable) {
    if (r.version() != 2) {
      throw CdrError(path + ": a mutable type in XCDR1 (parameter list) is not decoded");
    }
    const auto size = r.get<std::uint32_t>(path + " (DHEADER)");
    const std::size_t end = r.pos() + size;
    std::map<std::uint32_t, Sample> got;
    while (r.pos() < end) {
      const auto em = r.get<std::uint32_t>(path + " (EMHEADER)");
      const std::uint32_t lc = (em >> 28) & 0x7U;
      const std::uint32_t id = em & 0x0fffffffU;
      std::size_t len = 0;
      std::size_t start = 0;
      if (lc <= 3) {
        len = std::size_t{1} << lc;
        start = r.pos();
      } else {
        const std::size_t before = r.pos();
        const auto next = r.get<std::uint32_t>(path + " (NEXTINT)");
        static constexpr std::size_t kScale[] = {0, 0, 0, 0, 1, 1, 4, 8};
        len = lc == 4 ? next : 4 + next * kScale[lc];
        start = lc == 4 ? r.pos() : before;  // LC 5..7: the length is the member's own first word
        r.seek(start, path);
      }
      const auto it = std::find_if(t.members.begin(), t.members.end(), [&](const MemberNode& m) { return m.id == id; });
      if (it != t.members.end()) {
        got[it->id] = read_value(r, *it->type, member_path(*it), depth + 1);
      }
      r.seek(start + len, path);  // unknown members are skipped
    }
    r.seek(end, path);
    // In declaration order, whatever order the writer used; an absent optional member is null, an absent
    // required one (a writer with an older type) is left out.
    for (const MemberNode& m : t.members) {
      if (const auto g = got.find(m.id); g != got.end()) {
        o[m.name] = std::move(g->second);
      } else if (m.optional) {
        o[m.name] = nullptr;
      }
    }
    return o;
  }
  std::size_t end = 0;
  const bool dheader = t.extensibility == E::kAppendable && r.version() == 2;
  if (dheader) {
    const auto size = r.get<std::uint32_t>(path + " (DHEADER)");
    end = r.pos() + size;
  }
  for (const MemberNode& m : t.members) {
    if (dheader && r.pos() >= end) {
      break;  // a writer with an older (shorter) version of the type
    }
    if (m.optional) {
      if (r.version() != 2) {
        throw CdrError(member_path(m) + ": an optional member in XCDR1 is not decoded");
      }
      if (r.get<std::uint8_t>(member_path(m) + " (present)") == 0) {
        o[m.name] = nullptr;
        continue;
      }
    }
    o[m.name] = read_value(r, *m.type, member_path(m), depth + 1);
  }
  if (dheader) {
    r.seek(end, path);  // members of a newer version of the type are skipped
  }
  return o;
}

Sample read_value(CdrReader& r, const TypeNode& t, const std::string& path, int depth) {
  using K = TypeNode::Kind;
  if (depth > kMaxTypeDepth) {
    throw CdrError(path + ": nested deeper than 32");
  }
  switch (t.kind) {
    case K::kBool:
      return r.get<std::uint8_t>(path) != 0;
    case K::kByte:
    case K::kUInt8:
      return r.get<std::uint8_t>(path);
    case K::kInt8:
      return r.get<std::int8_t>(path);
    case K::kChar8:
      return std::string(1, static_cast<char>(r.get<std::uint8_t>(path)));
    case K::kInt16:
      return r.get<std::int16_t>(path);
    case K::kUInt16:
      return r.get<std::uint16_t>(path);
    case K::kInt32:
      return r.get<std::int32_t>(path);
    case K::kUInt32:
      return r.get<std::uint32_t>(path);
    case K::kInt64:
      return r.get<std::int64_t>(path);
    case K::kUInt64:
      return r.get<std::uint64_t>(path);
    case K::kFloat32:
      return static_cast<double>(r.get<float>(path));
    case K::kFloat64:
      return r.get<double>(path);
    case K::kString: {
      const auto n = r.get<std::uint32_t>(path + " (length)");
      if (n == 0) {
        return std::string();
      }
      std::string s = r.bytes(n, path);
      if (s.back() != '\0') {
        throw CdrError(path + ": string not terminated");
      }
      s.pop_back();
      return s;
    }
    case K::kEnum: {
      const std::int64_t v = read_enum_raw(r, t, path);
      const auto it = t.names.find(v);
      return it != t.names.end() ? Sample(it->second) : Sample(v);
    }
    case K::kBitmask: {
      const std::int64_t v = read_enum_raw(r, t, path);
      Sample a = Sample::array();
      for (int b = 0; b < 64; ++b) {
        if ((static_cast<std::uint64_t>(v) >> b & 1U) != 0) {
          const auto it = t.names.find(b);
          a.push_back(it != t.names.end() ? it->second : fmt::format("bit {}", b));
        }
      }
      return a;
    }
    case K::kStruct:
      return read_struct(r, t, path, depth);
    case K::kSequence:
    case K::kArray: {
      // XCDR2: a DHEADER (the collection's size in bytes) before collections of non-primitive elements.
      const bool dheader = r.version() == 2 && !t.element->is_primitive();
      std::size_t end = 0;
      if (dheader) {
        const auto size = r.get<std::uint32_t>(path + " (DHEADER)");
        end = r.pos() + size;
      }
      Sample a;
      if (t.kind == K::kSequence) {
        const auto n = r.get<std::uint32_t>(path + " (length)");
        a = read_elements(r, *t.element, n, path, depth);
      } else {
        if (t.dims.empty()) {
          throw CdrError(path + ": array without dimensions");
        }
        a = read_array(r, *t.element, t.dims, path, depth);
      }
      if (dheader) {
        r.seek(end, path);
      }
      return a;
    }
    case K::kUnsupported:
      throw CdrError(path + ": " + t.why + " is not decoded");
  }
  throw CdrError(path + ": unknown kind");
}

}  // namespace

std::string encoding_name(std::span<const std::uint8_t> s) {
  if (s.size() < 4) {
    return "too short for an encapsulation header";
  }
  const unsigned id = (unsigned{s[0]} << 8U) | s[1];
  static constexpr const char* kNames[] = {"XCDR1 big-endian",      "XCDR1 little-endian",  "PL_CDR1 big-endian",
                                           "PL_CDR1 little-endian", "encapsulation 0x0004", "encapsulation 0x0005",
                                           "XCDR2 big-endian",      "XCDR2 little-endian",  "D_CDR2 big-endian",
                                           "D_CDR2 little-endian",  "PL_CDR2 big-endian",   "PL_CDR2 little-endian"};
  return id < 12 ? kNames[id] : fmt::format("encapsulation 0x{:04x}", id);
}

Sample decode_cdr(const TypeNode& type, std::span<const std::uint8_t> s) {
  if (s.size() < 4) {
    throw CdrError("sample shorter than its 4-byte encapsulation header");
  }
  const unsigned id = (unsigned{s[0]} << 8U) | s[1];
  int version = 0;
  switch (id) {
    case 0x0000:
    case 0x0001:
      version = 1;
      break;
    case 0x0002:
    case 0x0003:
      throw CdrError("XCDR1 parameter-list encapsulation (PL_CDR) is not decoded");
    case 0x0006:
    case 0x0007:
    case 0x0008:
    case 0x0009:
    case 0x000a:
    case 0x000b:
      version = 2;
      break;
    default:
      throw CdrError(fmt::format("unknown encapsulation 0x{:04x}", id));
  }
  const bool big_endian = (id & 1U) == 0;
  CdrReader r(s.subspan(4), big_endian, version);
  if (type.kind != TypeNode::Kind::kStruct) {
    throw CdrError("topic type " + type.name + " is not a struct");
  }
  return read_value(r, type, "", 0);
}

std::string hex(std::span<const std::uint8_t> bytes, std::size_t max_bytes) {
  std::string s;
  const std::size_t n = std::min(bytes.size(), max_bytes);
  s.reserve(n * 3 + 4);
  for (std::size_t i = 0; i < n; ++i) {
    s += fmt::format("{}{:02x}", i == 0 ? "" : " ", bytes[i]);
  }
  if (n < bytes.size()) {
    s += " ...";
  }
  return s;
}

Sample field_at(const Sample& sample, const std::string& path) {
  const Sample* cur = &sample;
  std::size_t start = 0;
  while (start <= path.size()) {
    const std::size_t dot = path.find('.', start);
    const std::string part = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (cur->is_object() && cur->contains(part)) {
      cur = &(*cur)[part];
    } else if (cur->is_array() && !part.empty() && part.find_first_not_of("0123456789") == std::string::npos &&
               std::stoul(part) < cur->size()) {
      cur = &(*cur)[std::stoul(part)];
    } else {
      return nullptr;
    }
    if (dot == std::string::npos) {
      break;
    }
    start = dot + 1;
  }
  return *cur;
}

void flatten(const Sample& sample, const std::string& prefix, std::vector<std::pair<std::string, Sample>>& out) {
  if (sample.is_object()) {
    for (const auto& [k, v] : sample.items()) {
      flatten(v, prefix.empty() ? k : prefix + "." + k, out);
    }
  } else if (sample.is_array() && !(sample.empty())) {
    std::size_t i = 0;
    for (const auto& v : sample) {
      flatten(v, prefix + "." + std::to_string(i++), out);
    }
  } else {
    out.emplace_back(prefix, sample);
  }
}

}  // namespace ev4wd::spy
