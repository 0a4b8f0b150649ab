// A type tree (xtypes.hpp) as OMG IDL 4 text that an IDL parser reads back: every named type the root needs
// (structs, enums, bitmasks) declared before its first use, each inside its modules (`ev4wd::WheelState` in
// `module ev4wd { ... };`), with the extensibility, @key and @optional annotations of the TypeObject. This is the
// `omgidl` schema of an MCAP channel (docs/recording.md): Foxglove's and PlotJuggler's IDL readers decode the
// channel's CDR with it.
#pragma once

#include <string>

#include "xtypes.hpp"

namespace ev4wd::spy {

/// Why a type cannot be written as IDL: the part the type tree does not hold (a union, a map, ...).
class IdlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The IDL of `root` (a struct) and of every named type it uses. Throws IdlError naming the first part that
/// the tree could not resolve (TypeNode::unsupported()).
std::string idl_text(const TypeNode& root);

}  // namespace ev4wd::spy
