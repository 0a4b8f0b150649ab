// Parameter files: the shipped YAML equals the embedded presets; bad files name the file and the field.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "params/params_io.hpp"
#include "params/presets.hpp"

namespace ev4wd {
namespace {

std::string source_file(const std::string& rel) {
  return std::string(EV4WD_SOURCE_DIR) + "/" + rel;
}

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(ParamFiles, ShippedYamlEqualsTheEmbeddedPresets) {
  EXPECT_EQ(params_canonical_text(load_vehicle_params(source_file("deploy/params/vehicle-a.yaml"))),
            params_canonical_text(vehicle_a()));
  EXPECT_EQ(params_canonical_text(load_vehicle_params(source_file("deploy/params/vehicle-b.yaml"))),
            params_canonical_text(vehicle_b()));
  EXPECT_EQ(params_fingerprint(load_vehicle_params(source_file("deploy/params/vehicle-a.yaml"))),
            params_fingerprint(vehicle_a()));
  EXPECT_NE(params_fingerprint(vehicle_a()), params_fingerprint(vehicle_b()));
  EXPECT_EQ(params_canonical_text(load_vehicle_params(source_file("deploy/params/vehicle-a-inv.yaml"))),
            params_canonical_text(vehicle_a_inv()));
}

TEST(ParamFiles, VehicleAInvIsVehicleAWithInverterLossesOnly) {
  const VehicleParams a = vehicle_a();
  const VehicleParams inv = vehicle_a_inv();
  VehicleParams stripped = inv;
  for (DriveParams& d : stripped.drives) {
    EXPECT_FALSE(d.inverter.losses.lossless());
    d.inverter.losses = InverterLossParams{};
  }
  // The lossless sets keep their canonical text (and fingerprint): no inverter-loss lines at all.
  EXPECT_EQ(params_canonical_text(stripped), params_canonical_text(a));
  EXPECT_EQ(params_canonical_text(a).find("inv_"), std::string::npos);
  EXPECT_NE(params_fingerprint(inv), params_fingerprint(a));
  EXPECT_EQ(vehicle_from_name_or_file("vehicle-a-inv").name, "vehicle-a-inv");
}

TEST(ParamFiles, RearPairOfVehicleACarriesTheSeriesResistor) {
  const VehicleParams a = vehicle_a();
  EXPECT_EQ(a.drives[0].inverter.series_r_ohm, 0.0);
  EXPECT_EQ(a.drives[2].inverter.series_r_ohm, 0.12);
  EXPECT_EQ(a.drives[3].inverter.series_r_ohm, 0.12);
}

std::string mutate(const std::string& text, const std::string& from, const std::string& to) {
  std::string s = text;
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  s.replace(pos, from.size(), to);
  return s;
}

void expect_error(const std::string& text, const std::string& needle) {
  try {
    (void)parse_vehicle_params(text, "bad.yaml");
    FAIL() << "accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.yaml"), std::string::npos) << what;
    EXPECT_NE(what.find(needle), std::string::npos) << what;
  }
}

TEST(ParamFiles, BadValuesNameTheFileAndTheField) {
  const std::string good = read_file(source_file("deploy/params/vehicle-a.yaml"));
  expect_error(mutate(good, "mass_kg: 1110", "mass_kg: -1110"), "chassis.mass_kg: must be > 0");
  expect_error(mutate(good, "mass_kg: 1110", "mass_kg: heavy"), "chassis.mass_kg: not a number");
  expect_error(mutate(good, "mass_kg: 1110", "mass_kgg: 1110"), "chassis.mass_kgg: unknown field");
  expect_error(mutate(good, "  iz_kg_m2: 1343.1", ""), "chassis.iz_kg_m2: missing");
  expect_error(mutate(good, "pole_pairs: 8", "pole_pairs: 8.5"), "drives.front.motor.pole_pairs: must be a whole");
  expect_error(mutate(good, "vdc_v: 300", "vdc_v: .nan"), "drives.front.inverter.vdc_v: not finite");
  expect_error("name: x\n", "chassis: missing section");
  expect_error("[1, 2", "not valid YAML");
}

TEST(ParamFiles, BadInverterLossesNameTheField) {
  const std::string good = read_file(source_file("deploy/params/vehicle-a-inv.yaml"));
  const std::string inv = "drives.front.inverter.";
  // The switching-energy curve: complete, not beside the linear model, rising and non-negative up to the rating,
  // which covers the motor's current.
  expect_error(mutate(good, "      e_rec_b_j_per_a: 3.07066e-5", ""), inv + "e_rec_b_j_per_a: missing");
  expect_error(mutate(good, "      rated_current_a: 400", "      rated_current_a: 400\n      e_rec_j: 0.0065"),
               inv + "e_rec_j: the switching energies are given twice");
  expect_error(mutate(good, "e_rec_c_j_per_a2: -3.83832e-8", "e_rec_c_j_per_a2: -1.0e-7"),
               inv + "e_rec_c_j_per_a2: the switching energy would fall with current");
  expect_error(mutate(good, "e_ts_a_j: 4.99725e-4", "e_ts_a_j: -1e-4"), inv + "e_ts_a_j: must be >= 0");
  expect_error(mutate(good, "rated_current_a: 400", "rated_current_a: 50"),
               inv + "rated_current_a: below the motor's i_max_a");
  expect_error(mutate(good, "      rated_current_a: 400", ""), inv + "rated_current_a: missing");
  // The temperature columns.
  expect_error(mutate(good, "junction_temperature_c: 150", "junction_temperature_c: 175"),
               inv + "junction_temperature_c: must be in [25, 150] C");
  expect_error(mutate(good, "      r_f_25c_ohm: 0.00125", ""), inv + "r_f_25c_ohm: missing");
  // The linear model alone is still read (a = c = 0).
  std::string linear = good;
  for (const char* key : {"e_ts_a_j", "e_ts_b_j_per_a", "e_ts_c_j_per_a2", "e_rec_a_j", "e_rec_b_j_per_a",
                          "e_rec_c_j_per_a2", "rated_current_a"}) {
    for (int pass = 0; pass < 2; ++pass) {  // both drives
      const auto at = linear.find(std::string("      ") + key + ":");
      ASSERT_NE(at, std::string::npos) << key;
      linear.erase(at, linear.find('\n', at) + 1 - at);
    }
  }
  const std::string linear_keys = "      e_on_off_j: 0.016\n      e_rec_j: 0.0065\n      ref_current_a: 400\n";
  for (auto at = linear.find("      ref_voltage_v:"); at != std::string::npos;
       at = linear.find("      ref_voltage_v:", at + linear_keys.size() + 1)) {
    linear.insert(at, linear_keys);
  }
  const VehicleParams lin = parse_vehicle_params(linear, "linear.yaml");
  const InverterLossParams& l = lin.drives[0].inverter.losses;
  EXPECT_EQ(l.igbt.a_j, 0.0);
  EXPECT_DOUBLE_EQ(l.igbt.b_j_per_a, 0.016 / 400.0);
  EXPECT_DOUBLE_EQ(l.diode.b_j_per_a, 0.0065 / 400.0);
  EXPECT_EQ(l.diode.c_j_per_a2, 0.0);
}

TEST(ParamFiles, MissingFileIsAClearError) {
  try {
    (void)load_vehicle_params("/nonexistent/vehicle.yaml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/vehicle.yaml: cannot open"), std::string::npos);
  }
}

}  // namespace
}  // namespace ev4wd
