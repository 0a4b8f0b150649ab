#include "idl_text.hpp"

#include <fmt/format.h>

#include <cstdint>
#include <set>
#include <vector>

namespace ev4wd::spy {

namespace {

using K = TypeNode::Kind;

bool is_named(const TypeNode& t) {
  return t.kind == K::kStruct || t.kind == K::kEnum || t.kind == K::kBitmask;
}

/// "a::b::C" -> {"a", "b"} and "C".
std::vector<std::string> split_scope(const std::string& qualified, std::string& local) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t sep = qualified.find("::", start);
    if (sep == std::string::npos) {
      local = qualified.substr(start);
      return parts;
    }
    parts.push_back(qualified.substr(start, sep - start));
    start = sep + 2;
  }
}

/// The IDL name of a primitive (IDL 4.2, 7.4.1.4.4.2 and 7.4.13.4.4: int8 / uint8 are the explicit 8-bit types).
const char* primitive_name(K k) {
  switch (k) {
    case K::kBool:
      return "boolean";
    case K::kByte:
      return "octet";
    case K::kInt8:
      return "int8";
    case K::kUInt8:
      return "uint8";
    case K::kInt16:
      return "short";
    case K::kUInt16:
      return "unsigned short";
    case K::kInt32:
      return "long";
    case K::kUInt32:
      return "unsigned long";
    case K::kInt64:
      return "long long";
    case K::kUInt64:
      return "unsigned long long";
    case K::kFloat32:
      return "float";
    case K::kFloat64:
      return "double";
    case K::kChar8:
      return "char";
    default:
      return nullptr;
  }
}

/// A member's type as written before its name; arrays put their dimensions after the name (`suffix`).
std::string type_ref(const TypeNode& t, std::string& suffix) {
  if (const char* p = primitive_name(t.kind)) {
    return p;
  }
  switch (t.kind) {
    case K::kString:
      return t.bound > 0 ? fmt::format("string<{}>", t.bound) : "string";
    case K::kStruct:
    case K::kEnum:
    case K::kBitmask:
      return t.name;
    case K::kSequence: {
      std::string inner_suffix;
      const std::string e = type_ref(*t.element, inner_suffix);
      if (!inner_suffix.empty()) {
        throw IdlError("a sequence of arrays (anonymous array element) has no IDL without a typedef");
      }
      return t.bound > 0 ? fmt::format("sequence<{}, {}>", e, t.bound) : fmt::format("sequence<{}>", e);
    }
    case K::kArray: {
      std::string inner_suffix;
      const std::string e = type_ref(*t.element, inner_suffix);
      for (const auto d : t.dims) {
        suffix += fmt::format("[{}]", d);
      }
      suffix += inner_suffix;
      return e;
    }
    default:
      throw IdlError(t.why.empty() ? "a type the spy does not resolve" : t.why);
  }
}

class Writer {
 public:
  void declare(const TypeNode& t) {
    if (is_named(t) && !done_.insert(t.name).second) {
      return;
    }
    // What it uses first (declaration before use).
    if (t.element) {
      declare(*t.element);
    }
    for (const auto& m : t.members) {
      declare(*m.type);
    }
    if (is_named(t)) {
      emit(t);
    }
  }

  std::string finish() {
    enter({});
    return out_;
  }

 private:
  /// Closes and opens modules from the current scope to `scope`.
  void enter(const std::vector<std::string>& scope) {
    std::size_t common = 0;
    while (common < scope_.size() && common < scope.size() && scope_[common] == scope[common]) {
      ++common;
    }
    while (scope_.size() > common) {
      scope_.pop_back();
      out_ += pad() + "};\n";
    }
    for (std::size_t i = common; i < scope.size(); ++i) {
      out_ += pad() + "module " + scope[i] + " {\n";
      scope_.push_back(scope[i]);
    }
  }

  [[nodiscard]] std::string pad() const { return std::string(scope_.size() * 2, ' '); }

  void emit(const TypeNode& t) {
    std::string local;
    enter(split_scope(t.name, local));
    const std::string p = pad();
    switch (t.kind) {
      case K::kEnum: {
        if (t.bit_bound != 32) {
          out_ += fmt::format("{}@bit_bound({})\n", p, t.bit_bound);
        }
        out_ += p + "enum " + local + " {";
        bool first = true;
        std::int64_t next = 0;
        for (const auto& [value, name] : t.names) {
          out_ += first ? " " : ", ";
          if (value != next) {
            out_ += fmt::format("@value({}) ", value);
          }
          out_ += name;
          next = value + 1;
          first = false;
        }
        out_ += " };\n";
        break;
      }
      case K::kBitmask: {
        out_ += fmt::format("{}@bit_bound({})\n{}bitmask {} {{", p, t.bit_bound, p, local);
        bool first = true;
        for (const auto& [position, name] : t.names) {
          out_ += fmt::format("{}@position({}) {}", first ? " " : ", ", position, name);
          first = false;
        }
        out_ += " };\n";
        break;
      }
      case K::kStruct: {
        static constexpr const char* kExt[] = {"@final", "@appendable", "@mutable"};
        out_ += fmt::format("{}{}\n{}struct {} {{\n", p, kExt[static_cast<int>(t.extensibility)], p, local);
        for (const auto& m : t.members) {
          std::string suffix;
          const std::string type = type_ref(*m.type, suffix);
          std::string annotations;
          if (t.extensibility == TypeNode::Extensibility::kMutable) {
            annotations += fmt::format("@id({}) ", m.id);
          }
          annotations += m.key ? "@key " : "";
          annotations += m.optional ? "@optional " : "";
          out_ += fmt::format("{}  {}{} {}{};\n", p, annotations, type, m.name, suffix);
        }
        out_ += p + "};\n";
        break;
      }
      default:
        break;
    }
  }

  std::set<std::string> done_;
  std::vector<std::string> scope_;
  std::string out_;
};

}  // namespace

std::string idl_text(const TypeNode& root) {
  if (root.kind != K::kStruct) {
    throw IdlError("the topic type " + root.name + " is not a struct");
  }
  if (const std::string why = root.unsupported(); !why.empty()) {
    throw IdlError(why);
  }
  Writer w;
  w.declare(root);
  return w.finish();
}

}  // namespace ev4wd::spy
