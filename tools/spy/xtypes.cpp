// Type trees from XTypes complete TypeObjects (TypeResolver) and their IDL-like descriptions; the decoder of
// serialized samples over them is cdr_decoder.cpp.
#include "xtypes.hpp"

#include <dds/ddsi/ddsi_xt_typeinfo.h>
#include <fmt/format.h>

#include <bit>
#include <cstring>
#include <numeric>

namespace ev4wd::spy {

namespace {

// XTypes 1.3 type kinds that 0.10's generated header does not name.
constexpr std::uint8_t kTkInt8 = 0x0C;
constexpr std::uint8_t kTkUInt8 = 0x0D;

std::string hash_key(const DDS_XTypes_EquivalenceHash& h) {
  std::string s;
  for (const std::uint8_t b : h) {
    s += fmt::format("{:02x}", b);
  }
  return s;
}

std::shared_ptr<TypeNode> leaf(TypeNode::Kind kind, const char* name) {
  auto n = std::make_shared<TypeNode>();
  n->kind = kind;
  n->name = name;
  return n;
}

/// An enum or a bitmask (`t`, with a header and a sequence of literals or flags): its name, its bit bound and the
/// name of each literal or flag by `key` (the value of a literal, the position of a flag).
template <typename T, typename Seq, typename Key>
std::shared_ptr<TypeNode> named_values(TypeNode::Kind kind, const T& t, const Seq& seq, Key key) {
  auto n = leaf(kind, t.header.detail.type_name);
  n->bit_bound = t.header.common.bit_bound;
  for (std::uint32_t i = 0; i < seq._length; ++i) {
    n->names[key(seq._buffer[i].common)] = seq._buffer[i].detail.name;
  }
  return n;
}

std::shared_ptr<TypeNode> unsupported(std::string why) {
  auto n = std::make_shared<TypeNode>();
  n->kind = TypeNode::Kind::kUnsupported;
  n->name = std::string("?");  // not operator=(const char*): GCC 12 sees a false -Wrestrict in its inlined copy
  n->why = std::move(why);
  return n;
}

std::shared_ptr<const TypeNode> primitive(std::uint8_t d) {
  using K = TypeNode::Kind;
  switch (d) {
    case DDS_XTypes_TK_BOOLEAN:
      return leaf(K::kBool, "boolean");
    case DDS_XTypes_TK_BYTE:
      return leaf(K::kByte, "octet");
    case kTkInt8:
      return leaf(K::kInt8, "int8");
    case kTkUInt8:
      return leaf(K::kUInt8, "uint8");
    case DDS_XTypes_TK_INT16:
      return leaf(K::kInt16, "int16");
    case DDS_XTypes_TK_UINT16:
      return leaf(K::kUInt16, "uint16");
    case DDS_XTypes_TK_INT32:
      return leaf(K::kInt32, "int32");
    case DDS_XTypes_TK_UINT32:
      return leaf(K::kUInt32, "uint32");
    case DDS_XTypes_TK_INT64:
      return leaf(K::kInt64, "int64");
    case DDS_XTypes_TK_UINT64:
      return leaf(K::kUInt64, "uint64");
    case DDS_XTypes_TK_FLOAT32:
      return leaf(K::kFloat32, "float32");
    case DDS_XTypes_TK_FLOAT64:
      return leaf(K::kFloat64, "float64");
    case DDS_XTypes_TK_CHAR8:
      return leaf(K::kChar8, "char");
    case DDS_XTypes_TK_FLOAT128:
      return unsupported("float128");
    case DDS_XTypes_TK_CHAR16:
      return unsupported("wchar");
    default:
      return nullptr;
  }
}

}  // namespace

std::shared_ptr<const TypeNode> TypeResolver::resolve(const DDS_XTypes_TypeIdentifier& id) {
  return resolve(id, 0);
}

std::shared_ptr<const TypeNode> TypeResolver::resolve(const DDS_XTypes_TypeInformation& info) {
  return resolve(info.complete.typeid_with_size.type_id, 0);
}

std::shared_ptr<const TypeNode> TypeResolver::resolve(const DDS_XTypes_TypeIdentifier& id, int depth) {
  if (depth > kMaxTypeDepth) {
    return unsupported("types nested deeper than 32 (a recursive type)");
  }
  if (auto p = primitive(id._d)) {
    return p;
  }
  // A plain array, of small or of large bounds (the two bound types differ): its dimensions and its element.
  auto plain_array = [&](const auto& defn) {
    auto n = leaf(TypeNode::Kind::kArray, "array");
    const auto& b = defn.array_bound_seq;
    n->dims.assign(b._buffer, b._buffer + b._length);
    n->element = resolve(*defn.element_identifier, depth + 1);
    return n;
  };
  switch (id._d) {
    case DDS_XTypes_TI_STRING8_SMALL:
    case DDS_XTypes_TI_STRING8_LARGE: {
      auto n = leaf(TypeNode::Kind::kString, "string");
      n->bound = id._d == DDS_XTypes_TI_STRING8_SMALL ? id._u.string_sdefn.bound : id._u.string_ldefn.bound;
      return n;
    }
    case DDS_XTypes_TI_STRING16_SMALL:
    case DDS_XTypes_TI_STRING16_LARGE:
      return unsupported("wstring");
    case DDS_XTypes_TI_PLAIN_SEQUENCE_SMALL:
    case DDS_XTypes_TI_PLAIN_SEQUENCE_LARGE: {
      auto n = leaf(TypeNode::Kind::kSequence, "sequence");
      const bool small = id._d == DDS_XTypes_TI_PLAIN_SEQUENCE_SMALL;
      n->bound = small ? id._u.seq_sdefn.bound : id._u.seq_ldefn.bound;
      n->element =
          resolve(small ? *id._u.seq_sdefn.element_identifier : *id._u.seq_ldefn.element_identifier, depth + 1);
      return n;
    }
    case DDS_XTypes_TI_PLAIN_ARRAY_SMALL:
      return plain_array(id._u.array_sdefn);
    case DDS_XTypes_TI_PLAIN_ARRAY_LARGE:
      return plain_array(id._u.array_ldefn);
    case DDS_XTypes_TI_PLAIN_MAP_SMALL:
    case DDS_XTypes_TI_PLAIN_MAP_LARGE:
      return unsupported("map");
    case DDS_XTypes_EK_COMPLETE:
      return resolve_hashed(id, depth);
    case DDS_XTypes_EK_MINIMAL:
      return unsupported("a minimal type identifier (member names are only in complete types)");
    default:
      return unsupported(fmt::format("type identifier kind 0x{:02x}", id._d));
  }
}

std::shared_ptr<const TypeNode> TypeResolver::resolve_hashed(const DDS_XTypes_TypeIdentifier& id, int depth) {
  const std::string key = hash_key(id._u.equivalence_hash);
  if (const auto it = cache_.find(key); it != cache_.end()) {
    return it->second;
  }
  dds_typeobj_t* obj = nullptr;
  // dds_typeid_t wraps a DDS_XTypes_TypeIdentifier as its only member (ddsi_xt_impl.h), as dds_typeobj_t wraps a
  // DDS_XTypes_TypeObject: the casts are how Cyclone's own C code passes them.
  const dds_return_t rc = dds_get_typeobj(entity_, reinterpret_cast<const dds_typeid_t*>(&id), timeout_, &obj);
  if (rc != DDS_RETCODE_OK || obj == nullptr) {
    throw std::runtime_error(fmt::format("type {} not resolved: {}", key, dds_strretcode(rc)));
  }
  std::shared_ptr<TypeNode> n;
  try {
    const auto& to = *reinterpret_cast<const DDS_XTypes_TypeObject*>(obj);
    if (to._d != DDS_XTypes_EK_COMPLETE) {
      n = unsupported("not a complete type object");
    } else {
      const DDS_XTypes_CompleteTypeObject& c = to._u.complete;
      switch (c._d) {
        case DDS_XTypes_TK_ALIAS: {
          auto target = resolve(c._u.alias_type.body.common.related_type, depth + 1);
          dds_free_typeobj(obj);
          obj = nullptr;
          cache_[key] = target;
          return target;
        }
        case DDS_XTypes_TK_STRUCTURE: {
          const auto& s = c._u.struct_type;
          n = leaf(TypeNode::Kind::kStruct, s.header.detail.type_name);
          n->extensibility = (s.struct_flags & DDS_XTypes_IS_MUTABLE) != 0      ? TypeNode::Extensibility::kMutable
                             : (s.struct_flags & DDS_XTypes_IS_APPENDABLE) != 0 ? TypeNode::Extensibility::kAppendable
                                                                                : TypeNode::Extensibility::kFinal;
          if (s.header.base_type._d != DDS_XTypes_TK_NONE) {
            const auto base = resolve(s.header.base_type, depth + 1);
            if (base->kind == TypeNode::Kind::kStruct) {
              n->members = base->members;
            }
          }
          for (std::uint32_t i = 0; i < s.member_seq._length; ++i) {
            const auto& m = s.member_seq._buffer[i];
            MemberNode mn;
            mn.name = m.detail.name;
            mn.id = m.common.member_id;
            mn.optional = (m.common.member_flags & DDS_XTypes_IS_OPTIONAL) != 0;
            mn.key = (m.common.member_flags & DDS_XTypes_IS_KEY) != 0;
            mn.type = resolve(m.common.member_type_id, depth + 1);
            n->members.push_back(std::move(mn));
          }
          break;
        }
        case DDS_XTypes_TK_ENUM: {
          const auto& e = c._u.enumerated_type;
          n = named_values(TypeNode::Kind::kEnum, e, e.literal_seq, [](const auto& l) { return l.value; });
          break;
        }
        case DDS_XTypes_TK_BITMASK: {
          const auto& b = c._u.bitmask_type;
          n = named_values(TypeNode::Kind::kBitmask, b, b.flag_seq, [](const auto& f) { return f.position; });
          break;
        }
        case DDS_XTypes_TK_SEQUENCE: {
          const auto& s = c._u.sequence_type;
          n = leaf(TypeNode::Kind::kSequence, "sequence");
          n->bound = s.header.common.bound;
          n->element = resolve(s.element.common.type, depth + 1);
          break;
        }
        case DDS_XTypes_TK_ARRAY: {
          const auto& a = c._u.array_type;
          n = leaf(TypeNode::Kind::kArray, "array");
          n->dims.assign(a.header.common.bound_seq._buffer,
                         a.header.common.bound_seq._buffer + a.header.common.bound_seq._length);
          n->element = resolve(a.element.common.type, depth + 1);
          break;
        }
        case DDS_XTypes_TK_UNION:
          n = unsupported(fmt::format("union {}", c._u.union_type.header.detail.type_name));
          break;
        default:
          n = unsupported(fmt::format("type kind 0x{:02x}", c._d));
          break;
      }
    }
  } catch (...) {
    dds_free_typeobj(obj);
    throw;
  }
  dds_free_typeobj(obj);
  cache_[key] = n;
  return n;
}

std::string TypeNode::describe(int indent) const {
  using K = Kind;
  const std::string pad(static_cast<std::size_t>(indent) * 2, ' ');
  switch (kind) {
    case K::kStruct: {
      static constexpr const char* kExt[] = {"@final", "@appendable", "@mutable"};
      std::string s = fmt::format("{} struct {} {{\n", kExt[static_cast<int>(extensibility)], name);
      for (const auto& m : members) {
        s += fmt::format("{}  {}{}{} {};\n", pad, m.key ? "@key " : "", m.optional ? "@optional " : "",
                         m.type->describe(indent + 1), m.name);
      }
      return s + pad + "}";
    }
    case K::kEnum: {
      std::string s = "enum " + name + " {";
      for (const auto& [v, n] : names) {
        s += fmt::format(" {}={}", n, v);
      }
      return s + " }";
    }
    case K::kBitmask:
      return "bitmask " + name;
    case K::kSequence:
      return fmt::format("sequence<{}{}>", element->describe(indent), bound > 0 ? fmt::format(", {}", bound) : "");
    case K::kArray: {
      std::string s = element->describe(indent);
      for (const auto d : dims) {
        s += fmt::format("[{}]", d);
      }
      return s;
    }
    case K::kString:
      return bound > 0 ? fmt::format("string<{}>", bound) : "string";
    case K::kUnsupported:
      return "/* unsupported: " + why + " */";
    default:
      return name;
  }
}

std::string TypeNode::unsupported() const {
  if (kind == Kind::kUnsupported) {
    return why;
  }
  if (element) {
    return element->unsupported();
  }
  for (const auto& m : members) {
    if (const std::string w = m.type->unsupported(); !w.empty()) {
      return w + " (field " + m.name + ")";
    }
  }
  return {};
}

}  // namespace ev4wd::spy
