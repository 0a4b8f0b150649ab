// RAII owners of Cyclone DDS handles: one small non-copyable, movable class per kind of entity.
//
// Setup (constructors) throws DdsError; everything meant for the control loop is noexcept and returns
// dds_return_t (>= 0 success, < 0 a DDS_RETCODE_xxx; see error.hpp).
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <span>
#include <utility>

#include "dds/error.hpp"

namespace ev4wd::dds {

/// Owns one dds_entity_t and deletes it (with its children) on destruction.
class Entity {
 public:
  Entity() noexcept = default;
  explicit Entity(dds_entity_t handle) noexcept : handle_(handle) {}
  ~Entity() { reset(); }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }

  [[nodiscard]] dds_entity_t handle() const noexcept { return handle_; }
  [[nodiscard]] bool valid() const noexcept { return handle_ > 0; }
  explicit operator bool() const noexcept { return valid(); }

  /// Deletes the entity now. Deleting a parent already deleted it: the error is ignored, on purpose.
  void reset() noexcept {
    if (handle_ > 0) {
      static_cast<void>(dds_delete(handle_));
    }
    handle_ = 0;
  }

  /// The instance handle DDS uses for this entity in sample infos and statuses (e.g. a writer's publication handle).
  [[nodiscard]] dds_instance_handle_t instance_handle() const noexcept {
    dds_instance_handle_t ih = 0;
    return dds_get_instance_handle(handle_, &ih) < 0 ? 0 : ih;
  }

 protected:
  /// Adopts a freshly created handle, throwing if creation failed.
  static dds_entity_t adopt(dds_entity_t created, const char* what) { return check(created, what); }

 private:
  dds_entity_t handle_ = 0;
};

/// A domain participant. The domain id is always chosen by the caller (services: from configuration; tests and
/// benchmarks: a private id so that parallel runs never meet).
class Participant : public Entity {
 public:
  Participant() noexcept = default;
  explicit Participant(dds_domainid_t domain_id, const dds_qos_t* qos = nullptr)
      : Entity(adopt(dds_create_participant(domain_id, qos, nullptr), "dds_create_participant")),
        domain_id_(domain_id) {}
  [[nodiscard]] dds_domainid_t domain_id() const noexcept { return domain_id_; }

 private:
  dds_domainid_t domain_id_ = 0;
};

/// A read condition on a reader: triggers in a waitset while the reader holds samples in the given states.
class ReadCondition : public Entity {
 public:
  ReadCondition() noexcept = default;
  explicit ReadCondition(const Entity& reader, uint32_t mask = DDS_ANY_STATE)
      : Entity(adopt(dds_create_readcondition(reader.handle(), mask), "dds_create_readcondition")) {}
};

/// A guard condition: set by the application (e.g. a stop request from another thread) to wake a waitset.
/// Not for signal handlers (it takes a lock): there, set a flag (ShutdownSignal) and use a bounded wait.
class GuardCondition : public Entity {
 public:
  GuardCondition() noexcept = default;
  explicit GuardCondition(const Participant& participant)
      : Entity(adopt(dds_create_guardcondition(participant.handle()), "dds_create_guardcondition")) {}
  dds_return_t set(bool triggered = true) noexcept { return dds_set_guardcondition(handle(), triggered); }
  /// Reads and clears the trigger.
  bool take() noexcept {
    bool triggered = false;
    return dds_take_guardcondition(handle(), &triggered) >= 0 && triggered;
  }
};

/// A waitset. Attach conditions (or entities) with an attach value; wait returns the triggered values.
class WaitSet : public Entity {
 public:
  WaitSet() noexcept = default;
  explicit WaitSet(const Participant& participant)
      : Entity(adopt(dds_create_waitset(participant.handle()), "dds_create_waitset")) {}

  void attach(const Entity& condition, dds_attach_t value) {
    check(dds_waitset_attach(handle(), condition.handle(), value), "dds_waitset_attach");
  }
  dds_return_t detach(const Entity& condition) noexcept { return dds_waitset_detach(handle(), condition.handle()); }

  /// Blocks until a condition triggers or `timeout_ns` passes. Returns the number of triggered conditions
  /// (0 on timeout), their attach values written to `triggered` (as many as fit), or a negative return code.
  dds_return_t wait(std::span<dds_attach_t> triggered, dds_duration_t timeout_ns) noexcept {
    return dds_waitset_wait(handle(), triggered.data(), triggered.size(), timeout_ns);
  }
};

}  // namespace ev4wd::dds
