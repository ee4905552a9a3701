// The generated type step (fastddsgen -typeobject -cs on idl/flexarm.idl): CDR round trips
// through the PubSubTypes, the bounded/plain/keyed flags the QoS choices rely on, and the type
// objects that dynamic-type tools need.
#include <gtest/gtest.h>

#include <fastrtps/types/TypeObject.h>
#include <fastrtps/types/TypeObjectFactory.h>

#include <fastdds/rtps/common/SerializedPayload.h>
#include <cstdint>
#include <string>
#include <vector>

#include "dds/idl_types.hpp"

namespace flexarm::dds {
namespace {

using eprosima::fastrtps::rtps::SerializedPayload_t;

// Serializes `in` into a payload sized by the type's own size provider and deserializes it.
template <class T>
T round_trip(const T& in) {
  typename IdlType<T>::PubSubType type;
  T copy = in;
  const std::uint32_t size = type.getSerializedSizeProvider(&copy)();
  SerializedPayload_t payload(size);
  EXPECT_TRUE(type.serialize(&copy, &payload));
  EXPECT_EQ(payload.length, size);
  T out;
  EXPECT_TRUE(type.deserialize(&payload, &out));
  return out;
}

ilc::IlcInput make_ilc_input(std::size_t samples) {
  ilc::IlcInput in;
  in.plant_id(3);
  in.iteration(17);
  in.sample_time(0.004);
  in.u().resize(samples);
  for (std::size_t t = 0; t < samples; ++t) {
    // Distinct, non-representable-in-float values so that any lost precision shows.
    in.u()[t] = 0.1 * static_cast<double>(t) - 1.0 / 3.0;
  }
  return in;
}

TEST(IdlTypes, SensorSampleRoundTrip) {
  ilc::SensorSample in;
  in.plant_id(2);
  in.trial(-1);
  in.index(374);
  in.stamp_ns(1'700'000'000'123'456'789ULL);
  in.theta_m(0.123456789012345);
  in.arm_acc(-9.80665);
  in.theta_a_encoder(1e-300);

  const ilc::SensorSample out = round_trip(in);
  EXPECT_EQ(out, in);
  EXPECT_EQ(out.trial(), -1);
  EXPECT_EQ(out.stamp_ns(), 1'700'000'000'123'456'789ULL);
  EXPECT_EQ(out.theta_a_encoder(), 1e-300);
}

TEST(IdlTypes, IlcInputRoundTripTypicalTrial) {
  const ilc::IlcInput in = make_ilc_input(375);
  const ilc::IlcInput out = round_trip(in);
  ASSERT_EQ(out.u().size(), 375u);
  EXPECT_EQ(out, in);
}

TEST(IdlTypes, IlcInputRoundTripAtTheBound) {
  const ilc::IlcInput in = make_ilc_input(ilc::kMaxTrialSamples);
  const ilc::IlcInput out = round_trip(in);
  ASSERT_EQ(out.u().size(), static_cast<std::size_t>(ilc::kMaxTrialSamples));
  EXPECT_EQ(out, in);
  EXPECT_EQ(out.u().back(), in.u().back());
}

TEST(IdlTypes, IlcInputPastTheBoundDoesNotFitTheMaximumPayload) {
  ilc::IlcInputPubSubType type;
  ilc::IlcInput too_long = make_ilc_input(ilc::kMaxTrialSamples + 1);
  SerializedPayload_t payload(type.m_typeSize);  // what a non-reallocating pool reserves
  EXPECT_FALSE(type.serialize(&too_long, &payload));

  ilc::IlcInput at_bound = make_ilc_input(ilc::kMaxTrialSamples);
  EXPECT_TRUE(type.serialize(&at_bound, &payload));
}

TEST(IdlTypes, MaximumSizesFollowTheBounds) {
  // SensorSample: 3 x uint32/int32 (12), pad to 8 (4), uint64 + 3 doubles (32) = 48 bytes,
  // plus 4 bytes of encapsulation.
  EXPECT_EQ(ilc::SensorSamplePubSubType().m_typeSize, 48u + 4u);
  // IlcInput: at least 65536 doubles.
  EXPECT_GE(ilc::IlcInputPubSubType().m_typeSize, ilc::kMaxTrialSamples * sizeof(double));
  // PlantTrial: four sequences of 65536 doubles, about 2 MiB; the QoS memory bounds in
  // deploy/profiles/flexarm.xml are computed from this.
  const std::uint32_t plant_trial = ilc::PlantTrialPubSubType().m_typeSize;
  EXPECT_GE(plant_trial, 4u * ilc::kMaxTrialSamples * sizeof(double));
  EXPECT_LT(plant_trial, 4u * ilc::kMaxTrialSamples * sizeof(double) + 4096u);
}

TEST(IdlTypes, LoopTypesAreBoundedPlainAndUnkeyed) {
  // Data-sharing and zero-copy need bounded, plain, unkeyed types.
  ilc::SensorSamplePubSubType sensor;
  ilc::ActuatorCommandPubSubType command;
  ilc::ArmAngleEstimatePubSubType estimate;
  for (const eprosima::fastdds::dds::TopicDataType* type :
       {static_cast<eprosima::fastdds::dds::TopicDataType*>(&sensor),
        static_cast<eprosima::fastdds::dds::TopicDataType*>(&command),
        static_cast<eprosima::fastdds::dds::TopicDataType*>(&estimate)}) {
    SCOPED_TRACE(type->getName());
    EXPECT_TRUE(type->is_bounded());
    EXPECT_TRUE(type->is_plain());
    EXPECT_FALSE(type->m_isGetKeyDefined);
  }
}

TEST(IdlTypes, TrialAndControlTypesAreKeyedAndNotPlain) {
  // Keyed, so never eligible for data-sharing whatever the other flags say.
  ilc::IlcInputPubSubType ilc_input;
  ilc::EstimateTrialPubSubType estimate_trial;
  ilc::CommandTrialPubSubType command_trial;
  ilc::PlantTrialPubSubType plant_trial;
  ilc::TrialControlPubSubType trial_control;
  ilc::TrialStatePubSubType trial_state;
  ilc::ServiceStatusPubSubType status;
  using Type = eprosima::fastdds::dds::TopicDataType;
  for (const Type* type : {static_cast<Type*>(&ilc_input), static_cast<Type*>(&estimate_trial),
                           static_cast<Type*>(&command_trial), static_cast<Type*>(&plant_trial), static_cast<Type*>(&trial_control),
                           static_cast<Type*>(&trial_state), static_cast<Type*>(&status)}) {
    SCOPED_TRACE(type->getName());
    EXPECT_TRUE(type->m_isGetKeyDefined);
    EXPECT_FALSE(type->is_plain());
  }
  // Bounded sequences and strings keep a type bounded...
  EXPECT_TRUE(estimate_trial.is_bounded());
  EXPECT_TRUE(command_trial.is_bounded());
  // ...but fastddsgen 2.3 reports every struct with an enum member as unbounded and not
  // plain, even a fixed-size one such as TrialControl (IlcInput since it carries its purpose).
  EXPECT_FALSE(ilc_input.is_bounded());
  EXPECT_FALSE(plant_trial.is_bounded());
  EXPECT_FALSE(trial_control.is_bounded());
  EXPECT_FALSE(trial_state.is_bounded());
  EXPECT_FALSE(status.is_bounded());
}

TEST(IdlTypes, TraitNamesMatchGeneratedNames) {
  EXPECT_EQ(ilc::SensorSamplePubSubType().getName(), IdlType<ilc::SensorSample>::kTypeName);
  EXPECT_EQ(ilc::ActuatorCommandPubSubType().getName(), IdlType<ilc::ActuatorCommand>::kTypeName);
  EXPECT_EQ(ilc::ArmAngleEstimatePubSubType().getName(), IdlType<ilc::ArmAngleEstimate>::kTypeName);
  EXPECT_EQ(ilc::IlcInputPubSubType().getName(), IdlType<ilc::IlcInput>::kTypeName);
  EXPECT_EQ(ilc::PlantTrialPubSubType().getName(), IdlType<ilc::PlantTrial>::kTypeName);
  EXPECT_EQ(ilc::EstimateTrialPubSubType().getName(), IdlType<ilc::EstimateTrial>::kTypeName);
  EXPECT_EQ(ilc::CommandTrialPubSubType().getName(), IdlType<ilc::CommandTrial>::kTypeName);
  EXPECT_EQ(ilc::TrialControlPubSubType().getName(), IdlType<ilc::TrialControl>::kTypeName);
  EXPECT_EQ(ilc::TrialStatePubSubType().getName(), IdlType<ilc::TrialState>::kTypeName);
  EXPECT_EQ(ilc::ServiceStatusPubSubType().getName(), IdlType<ilc::ServiceStatus>::kTypeName);
  EXPECT_EQ(ilc::PlantDiagnosticsPubSubType().getName(),
            IdlType<ilc::PlantDiagnostics>::kTypeName);
}

TEST(IdlTypes, TypeObjectsAreRegistered) {
  register_idl_type_objects();
  register_idl_type_objects();  // idempotent
  auto* factory = eprosima::fastrtps::types::TypeObjectFactory::get_instance();

  const auto* complete = factory->get_type_object("ilc::SensorSample", true);
  ASSERT_NE(complete, nullptr);
  ASSERT_EQ(complete->_d(), eprosima::fastrtps::types::EK_COMPLETE);
  // plant_id, trial, attempt, index, stamp_ns, theta_m, arm_acc, theta_a_encoder
  EXPECT_EQ(complete->complete().struct_type().member_seq().size(), 8u);
  EXPECT_EQ(complete->complete().struct_type().member_seq()[2].detail().name(), "attempt");
  EXPECT_EQ(complete->complete().struct_type().member_seq()[5].detail().name(), "theta_m");

  EXPECT_NE(factory->get_type_object("ilc::SensorSample", false), nullptr);
  EXPECT_NE(factory->get_type_identifier("ilc::SensorSample", true), nullptr);
  EXPECT_NE(factory->get_type_object("ilc::PlantTrial", true), nullptr);
  EXPECT_NE(factory->get_type_object("ilc::ServiceStatus", true), nullptr);
}

}  // namespace
}  // namespace flexarm::dds
