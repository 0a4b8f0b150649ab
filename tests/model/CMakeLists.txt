# The plant's models: the PMSM circuit, the inverter loss, the Magic Formula tire and the vehicle.
ev4wd_add_gtest(test_model test_pmsm.cpp test_inverter_loss.cpp test_tire.cpp test_vehicle.cpp)
target_link_libraries(test_model PRIVATE ev4wd_model ev4wd_control ev4wd_params)
target_compile_definitions(test_model PRIVATE EV4WD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
