#include "raw_type.hpp"

#include <dds/ddsi/ddsi_serdata.h>
#include <dds/ddsi/ddsi_sertype.h>
#include <dds/ddsi/q_radmin.h>

#include <cstdio>
#include <cstring>
#include <new>
#include <vector>

namespace ev4wd::spy {

namespace {

// Cyclone's C structs are extended by embedding them first (standard layout), as its own sertypes do.
struct RawSertype {
  ddsi_sertype c;
};

struct RawSerdata {
  ddsi_serdata c;
  std::vector<unsigned char> bytes;  // the serialized sample, encapsulation header included; empty for a key
};

RawSerdata* make(const ddsi_sertype* type, ddsi_serdata_kind kind) {
  auto* d = new (std::nothrow) RawSerdata;
  if (d != nullptr) {
    ddsi_serdata_init(&d->c, type, kind);
    d->c.hash = 0;  // one instance: every sample has the same (empty) key
  }
  return d;
}

RawSerdata* raw(const ddsi_serdata* d) {
  return reinterpret_cast<RawSerdata*>(const_cast<ddsi_serdata*>(d));
}

bool eqkey(const ddsi_serdata*, const ddsi_serdata*) {
  return true;
}
uint32_t get_size(const ddsi_serdata* d) {
  return static_cast<uint32_t>(raw(d)->bytes.size());
}

ddsi_serdata* from_ser(const ddsi_sertype* type, ddsi_serdata_kind kind, const nn_rdata* fragchain, size_t size) {
  RawSerdata* d = make(type, kind);
  if (d == nullptr) {
    return nullptr;
  }
  try {
    d->bytes.resize(size);
    // Fragments may overlap; each adds what lies beyond what was copied so far (as Cyclone's own from_ser).
    std::size_t off = 0;
    for (const nn_rdata* f = fragchain; f != nullptr; f = f->nextfrag) {
      if (f->maxp1 > off && f->maxp1 <= size) {
        const auto* payload = NN_RMSG_PAYLOADOFF(f->rmsg, NN_RDATA_PAYLOAD_OFF(f));
        std::memcpy(d->bytes.data() + off, payload + (off - f->min), f->maxp1 - off);
        off = f->maxp1;
      }
    }
    d->bytes.resize(off);
  } catch (...) {
    delete d;
    return nullptr;
  }
  return &d->c;
}

ddsi_serdata* from_ser_iov(const ddsi_sertype* type, ddsi_serdata_kind kind, ddsrt_msg_iovlen_t niov,
                           const ddsrt_iovec_t* iov, size_t size) {
  RawSerdata* d = make(type, kind);
  if (d == nullptr) {
    return nullptr;
  }
  try {
    d->bytes.reserve(size);
    for (ddsrt_msg_iovlen_t i = 0; i < niov; ++i) {
      const auto* p = static_cast<const unsigned char*>(iov[i].iov_base);
      d->bytes.insert(d->bytes.end(), p, p + iov[i].iov_len);
    }
  } catch (...) {
    delete d;
    return nullptr;
  }
  return &d->c;
}

ddsi_serdata* from_keyhash(const ddsi_sertype* type, const ddsi_keyhash*) {
  RawSerdata* d = make(type, SDK_KEY);
  return d != nullptr ? &d->c : nullptr;
}

ddsi_serdata* from_sample(const ddsi_sertype*, ddsi_serdata_kind, const void*) {
  return nullptr;  // the spy never writes
}

void to_ser(const ddsi_serdata* d, size_t off, size_t sz, void* buf) {
  const auto& b = raw(d)->bytes;
  if (off < b.size()) {
    std::memcpy(buf, b.data() + off, std::min(sz, b.size() - off));
  }
}

ddsi_serdata* to_ser_ref(const ddsi_serdata* d, size_t off, size_t, ddsrt_iovec_t* ref) {
  auto& b = raw(d)->bytes;
  ref->iov_base = b.data() + std::min(off, b.size());
  ref->iov_len = static_cast<ddsrt_iov_len_t>(b.size() - std::min(off, b.size()));
  return ddsi_serdata_ref(d);
}

void to_ser_unref(ddsi_serdata* d, const ddsrt_iovec_t*) {
  ddsi_serdata_unref(d);
}

bool to_sample(const ddsi_serdata*, void*, void**, void*) {
  return false;  // only dds_takecdr / dds_readcdr are used on a raw reader
}

ddsi_serdata* to_untyped(const ddsi_serdata* d) {
  RawSerdata* k = make(d->type, SDK_KEY);
  return k != nullptr ? &k->c : nullptr;
}

bool untyped_to_sample(const ddsi_sertype*, const ddsi_serdata*, void*, void**, void*) {
  return false;
}

void free_serdata(ddsi_serdata* d) {
  delete raw(d);
}

size_t print(const ddsi_sertype*, const ddsi_serdata* d, char* buf, size_t size) {
  return static_cast<size_t>(std::snprintf(buf, size, "(%zu bytes of raw CDR)", raw(d)->bytes.size()));
}

void get_keyhash(const ddsi_serdata*, ddsi_keyhash* buf, bool) {
  std::memset(buf->value, 0, sizeof(buf->value));
}

const ddsi_serdata_ops kSerdataOps = [] {
  ddsi_serdata_ops o{};
  o.eqkey = eqkey;
  o.get_size = get_size;
  o.from_ser = from_ser;
  o.from_ser_iov = from_ser_iov;
  o.from_keyhash = from_keyhash;
  o.from_sample = from_sample;
  o.to_ser = to_ser;
  o.to_ser_ref = to_ser_ref;
  o.to_ser_unref = to_ser_unref;
  o.to_sample = to_sample;
  o.to_untyped = to_untyped;
  o.untyped_to_sample = untyped_to_sample;
  o.free = free_serdata;
  o.print = print;
  o.get_keyhash = get_keyhash;
  return o;
}();

void free_sertype(ddsi_sertype* t) {
  ddsi_sertype_fini(t);
  delete reinterpret_cast<RawSertype*>(t);
}
void zero_samples(const ddsi_sertype*, void*, size_t) {}
void realloc_samples(void** ptrs, const ddsi_sertype*, void*, size_t, size_t count) {
  for (size_t i = 0; i < count; ++i) {
    ptrs[i] = nullptr;
  }
}
void free_samples(const ddsi_sertype*, void**, size_t, dds_free_op_t) {}
bool equal(const ddsi_sertype*, const ddsi_sertype*) {
  return true;  // same ops and type name (compared by Cyclone before this) are the same raw type
}
uint32_t hash(const ddsi_sertype*) {
  return 0x5eed0c0dU;
}

const ddsi_sertype_ops kSertypeOps = [] {
  ddsi_sertype_ops o{};
  o.version = ddsi_sertype_v0;
  o.free = free_sertype;
  o.zero_samples = zero_samples;
  o.realloc_samples = realloc_samples;
  o.free_samples = free_samples;
  o.equal = equal;
  o.hash = hash;
  return o;
}();

}  // namespace

dds_entity_t create_raw_topic(dds_entity_t participant, const std::string& topic, const std::string& type_name,
                              const ddsi_sertype** used) {
  auto* t = new (std::nothrow) RawSertype;
  if (t == nullptr) {
    return DDS_RETCODE_OUT_OF_RESOURCES;
  }
  ddsi_sertype_init(&t->c, type_name.c_str(), &kSertypeOps, &kSerdataOps, true);
  ddsi_sertype* st = &t->c;
  // Cyclone takes the reference it is given, also when it finds an equal sertype or fails after the lookup
  // (dds_topic.c, 0.10.2): ours is freed through its ops then, never here.
  const dds_entity_t rc = dds_create_topic_sertype(participant, topic.c_str(), &st, nullptr, nullptr, nullptr);
  if (used != nullptr) {
    *used = rc < 0 ? nullptr : st;  // the sertype the topic has (an equal one found may replace ours)
  }
  return rc;
}

ddsi_serdata* raw_sample(const ddsi_sertype* type, std::span<const std::uint8_t> serialized) {
  ddsrt_iovec_t iov{};
  iov.iov_base = const_cast<std::uint8_t*>(serialized.data());  // read only (from_ser_iov copies)
  iov.iov_len = static_cast<ddsrt_iov_len_t>(serialized.size());
  return from_ser_iov(type, SDK_DATA, 1, &iov, serialized.size());
}

}  // namespace ev4wd::spy
