#include "any_reader.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_xt_typeinfo.h>
#include <fmt/format.h>

#include <array>

#include "raw_type.hpp"

namespace ev4wd::spy {

const EndpointInfo* type_source(const Discovery& d, const std::string& topic, const Filters& filters, bool& any) {
  any = false;
  const EndpointInfo* untyped = nullptr;
  for (const auto& [guid, e] : d.endpoints()) {
    if (!e.writer || !e.alive || e.topic != topic || !filters.match(e.topic, e.type) ||
        d.self_guid() == e.participant_guid) {
      continue;
    }
    any = true;
    if (e.has_typeinfo) {
      return &e;
    }
    untyped = untyped != nullptr ? untyped : &e;
  }
  return untyped;  // no writer offers type information: a raw reader of the first one's type name
}

AnyReader::AnyReader(const dds::Participant& participant, const EndpointInfo& writer, const AnyReaderOptions& o)
    : topic_(writer.topic), type_name_(writer.type) {
  const dds_typeinfo_t* ti = o.raw ? nullptr : writer.typeinfo();
  dds_entity_t t = 0;
  if (ti == nullptr) {
    // No type information: a reader of the raw type, matched by type name; samples shown as raw CDR.
    t = create_raw_topic(participant.handle(), topic_, type_name_);
    if (t < 0) {
      throw NotReadable(
          fmt::format("{}: the writer offers no type information and a raw reader of type {} cannot "
                      "be created ({})",
                      topic_, type_name_, dds_strretcode(t)));
    }
    type_error_ = writer.typeinfo() == nullptr ? "the writer offers no type information (XTypes TypeInformation)"
                                               : "read as raw CDR (the type was not resolved)";
  } else {
    const dds_return_t rc =
        dds_create_topic_descriptor(DDS_FIND_SCOPE_GLOBAL, participant.handle(), ti, o.lookup_timeout_ns, &descriptor_);
    if (rc != DDS_RETCODE_OK) {
      descriptor_ = nullptr;
      throw NotReadable(fmt::format("type {} of {}: type lookup failed ({}) within {} s", type_name_, topic_,
                                    dds_strretcode(rc), static_cast<double>(o.lookup_timeout_ns) * 1e-9));
    }
    t = dds_create_topic(participant.handle(), descriptor_, topic_.c_str(), nullptr, nullptr);
    if (t < 0) {
      throw NotReadable(fmt::format("{}: cannot create the topic ({})", topic_, dds_strretcode(t)));
    }
  }
  topic_entity_ = dds::Entity(t);
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, o.depth);
  dds_qset_deadline(q, o.deadline_ns);
  if (!o.partition.empty()) {
    const char* names[] = {o.partition.c_str()};
    dds_qset_partition(q, 1, names);
  }
  const dds_entity_t r = dds_create_reader(participant.handle(), t, q, nullptr);
  dds_delete_qos(q);
  if (r < 0) {
    throw NotReadable(fmt::format("{}: cannot create a reader ({})", topic_, dds_strretcode(r)));
  }
  reader_ = dds::Entity(r);
  if (ti == nullptr) {
    return;
  }
  try {
    TypeResolver own(participant.handle(), o.lookup_timeout_ns);
    TypeResolver& resolver = o.resolver != nullptr ? *o.resolver : own;
    // dds_typeinfo_t wraps a DDS_XTypes_TypeInformation as its only member (ddsi_xt_impl.h).
    type_ = resolver.resolve(*reinterpret_cast<const DDS_XTypes_TypeInformation*>(ti));
    if (const std::string why = type_->unsupported(); !why.empty()) {
      type_error_ = "the type has parts the decoder does not read: " + why;
    }
  } catch (const std::exception& e) {
    type_error_ = e.what();
    type_.reset();
  }
}

AnyReader::~AnyReader() {
  reader_.reset();
  topic_entity_.reset();
  if (descriptor_ != nullptr) {
    dds_delete_topic_descriptor(descriptor_);
  }
}

dds_return_t AnyReader::take(std::vector<Received>& out, std::size_t max) noexcept {
  out.clear();
  try {
    out.reserve(std::min<std::size_t>(max, 64));
  } catch (const std::exception&) {
    return DDS_RETCODE_OUT_OF_RESOURCES;
  }
  bool alloc_failed = false;
  const dds_return_t n = take_each(
      [&](std::span<const std::uint8_t> bytes, const dds_sample_info_t& info) {
        try {
          out.push_back(Received{{bytes.begin(), bytes.end()}, info});
        } catch (const std::exception&) {
          alloc_failed = true;
          return false;
        }
        return true;
      },
      max);
  if (alloc_failed) {
    return DDS_RETCODE_OUT_OF_RESOURCES;
  }
  return n < 0 ? n : static_cast<dds_return_t>(out.size());
}

dds_return_t AnyReader::take_each(
    const std::function<bool(std::span<const std::uint8_t>, const dds_sample_info_t&)>& each,
    std::size_t max) noexcept {
  static constexpr std::size_t kBatch = 64;
  std::array<ddsi_serdata*, kBatch> sd{};
  std::array<dds_sample_info_t, kBatch> info{};
  std::size_t taken = 0;
  bool go_on = true;
  try {
    while (go_on && taken < max) {
      const std::size_t want = std::min(kBatch, max - taken);
      const dds_return_t n =
          dds_takecdr(reader_.handle(), sd.data(), static_cast<uint32_t>(want), info.data(), DDS_ANY_STATE);
      if (n < 0) {
        return n;
      }
      for (dds_return_t i = 0; i < n; ++i) {
        ddsi_serdata* d = sd[static_cast<std::size_t>(i)];
        if (go_on && info[static_cast<std::size_t>(i)].valid_data) {
          scratch_.resize(ddsi_serdata_size(d));
          ddsi_serdata_to_ser(d, 0, scratch_.size(), scratch_.data());
          go_on = each(scratch_, info[static_cast<std::size_t>(i)]);
          ++taken;
        }
        ddsi_serdata_unref(d);
      }
      if (static_cast<std::size_t>(n) < want) {
        break;
      }
    }
  } catch (const std::exception&) {
    return DDS_RETCODE_OUT_OF_RESOURCES;
  }
  return static_cast<dds_return_t>(taken);
}

}  // namespace ev4wd::spy
