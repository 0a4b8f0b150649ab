// The generated topic types (idl/ev4wd.idl via idlc) and their traits: descriptor, topic name, QoS row.
#pragma once

// idlc's C output is not written for our C++ warning set; keep its diagnostics out of ours.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wconversion"
#include "ev4wd.h"
#pragma GCC diagnostic pop

#include <type_traits>

#include "dds/qos.hpp"

namespace ev4wd::dds {

/// Specialised for every topic type: its descriptor, DDS topic name and row of the QoS table.
template <typename T>
struct TopicTraits;

#define EV4WD_DDS_TOPIC(type, topic_name, kind_value)                                           \
  template <>                                                                                   \
  struct TopicTraits<ev4wd_##type> {                                                            \
    static const dds_topic_descriptor_t* descriptor() noexcept { return &ev4wd_##type##_desc; } \
    static constexpr const char* kName = topic_name;                                            \
    static constexpr TopicKind kKind = kind_value;                                              \
  }

EV4WD_DDS_TOPIC(WheelCommand, "ev4wd_WheelCommand", TopicKind::kWheelCommand);
EV4WD_DDS_TOPIC(WheelState, "ev4wd_WheelState", TopicKind::kWheelState);
EV4WD_DDS_TOPIC(VehicleState, "ev4wd_VehicleState", TopicKind::kVehicleState);
EV4WD_DDS_TOPIC(MotionDemand, "ev4wd_MotionDemand", TopicKind::kMotionDemand);
EV4WD_DDS_TOPIC(AllocatorStatus, "ev4wd_AllocatorStatus", TopicKind::kAllocatorStatus);
EV4WD_DDS_TOPIC(RunControl, "ev4wd_RunControl", TopicKind::kRunControl);
EV4WD_DDS_TOPIC(ServiceStatus, "ev4wd_ServiceStatus", TopicKind::kServiceStatus);
EV4WD_DDS_TOPIC(PlantStep, "ev4wd_PlantStep", TopicKind::kPlantStep);

#undef EV4WD_DDS_TOPIC

/// A topic type: generated, fixed-size and trivially copyable, so take() copies into caller storage and never
/// allocates (the types are @final structs without strings or sequences).
template <typename T>
concept TopicType = std::is_trivially_copyable_v<T> && requires {
  {TopicTraits<T>::descriptor()};
  {TopicTraits<T>::kName};
};

}  // namespace ev4wd::dds
