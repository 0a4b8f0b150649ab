// Any type, with field names: a type tree built from XTypes complete TypeObjects (Cyclone's type lookup,
// dds_get_typeobj; xtypes.cpp) and a decoder of serialized samples (XCDR1 and XCDR2, either byte order) over that
// tree into JSON (cdr_decoder.cpp). What the decoder cannot read (unions, maps, 128-bit floats, XCDR1 parameter lists)
// is refused with a reason, and the caller shows the sample as hex. docs/spy.md, "echo".
#pragma once

#include <dds/dds.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

struct DDS_XTypes_TypeIdentifier;
struct DDS_XTypes_TypeInformation;

namespace ev4wd::spy {

/// A decoded sample: an object with the fields in declaration order.
using Sample = nlohmann::ordered_json;

/// A bad or unsupported serialized sample: names the byte offset and the field being read.
class CdrError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct TypeNode;

/// Nesting of types (and of values) refused beyond this depth: a recursive type.
inline constexpr int kMaxTypeDepth = 32;

struct MemberNode {
  std::string name;
  std::uint32_t id = 0;
  bool optional = false;
  bool key = false;
  std::shared_ptr<const TypeNode> type;
};

/// One type: a primitive, a string, an enum or bitmask, a struct, a sequence or an array, or something the
/// decoder cannot read (`kUnsupported`, with `why`).
struct TypeNode {
  enum class Kind {
    kBool,
    kByte,
    kInt8,
    kUInt8,
    kInt16,
    kUInt16,
    kInt32,
    kUInt32,
    kInt64,
    kUInt64,
    kFloat32,
    kFloat64,
    kChar8,
    kString,
    kEnum,
    kBitmask,
    kStruct,
    kSequence,
    kArray,
    kUnsupported
  };
  enum class Extensibility { kFinal, kAppendable, kMutable };
  Kind kind = Kind::kUnsupported;
  std::string name;  // the qualified type name (structs, enums, bitmasks), or the kind ("int32", "string")
  std::string why;   // kUnsupported: what it is
  Extensibility extensibility = Extensibility::kFinal;
  std::vector<MemberNode> members;            // kStruct, base type's members first
  std::map<std::int64_t, std::string> names;  // kEnum: value -> literal; kBitmask: position -> flag
  std::uint32_t bit_bound = 32;               // kEnum, kBitmask
  std::shared_ptr<const TypeNode> element;    // kSequence, kArray
  std::vector<std::uint32_t> dims;            // kArray
  std::uint32_t bound = 0;                    // kSequence, kString: 0 = unbounded

  /// A one-line IDL-like description (`typeof`): "struct foo::Reading { int32 id; string label; ... }".
  [[nodiscard]] std::string describe(int indent = 0) const;
  /// The first unsupported type in the tree ("" if every part can be decoded).
  [[nodiscard]] std::string unsupported() const;
  /// A primitive (bool up to char8): no DHEADER before a collection of them (XCDR2).
  [[nodiscard]] bool is_primitive() const { return kind <= Kind::kChar8 && kind != Kind::kString; }
};

/// Resolves TypeIdentifiers into TypeNodes through `entity`'s domain (local type library first, then type lookup
/// requests to the writers, waiting up to `timeout` per type). Throws std::runtime_error naming the type that
/// could not be resolved.
class TypeResolver {
 public:
  TypeResolver(dds_entity_t entity, dds_duration_t timeout) : entity_(entity), timeout_(timeout) {}
  std::shared_ptr<const TypeNode> resolve(const DDS_XTypes_TypeIdentifier& id);
  /// The complete type of a TypeInformation (what discovery carries).
  std::shared_ptr<const TypeNode> resolve(const DDS_XTypes_TypeInformation& info);

 private:
  std::shared_ptr<const TypeNode> resolve_hashed(const DDS_XTypes_TypeIdentifier& id, int depth);
  std::shared_ptr<const TypeNode> resolve(const DDS_XTypes_TypeIdentifier& id, int depth);

  dds_entity_t entity_;
  dds_duration_t timeout_;
  std::map<std::string, std::shared_ptr<const TypeNode>> cache_;  // by equivalence hash
};

/// Decodes one serialized sample (with its 4-byte encapsulation header, as on the wire) into a JSON object with
/// the type's field names; enums as their literal names, bitmasks as lists of flag names. Throws CdrError.
Sample decode_cdr(const TypeNode& type, std::span<const std::uint8_t> serialized);

/// The encapsulation of a serialized sample ("XCDR1 little-endian", ...), from its header.
std::string encoding_name(std::span<const std::uint8_t> serialized);

/// "00 01 02 ..." (lower-case, space separated), at most `max_bytes` then "..." .
std::string hex(std::span<const std::uint8_t> bytes, std::size_t max_bytes = 4096);

/// The value at a dotted path ("wheel.torque_nm", "tires.2.fz_n"); null if absent.
Sample field_at(const Sample& sample, const std::string& path);

/// Leaves of `sample` flattened to ("a.b.0", value) in field order (CSV columns).
void flatten(const Sample& sample, const std::string& prefix, std::vector<std::pair<std::string, Sample>>& out);

}  // namespace ev4wd::spy
