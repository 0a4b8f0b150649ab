# The recorder's intake without DDS: a received sample validated, converted and fed to the record assembler (an
# invalid one, or a WheelState from a writer outside its wheel's partition, rejected); the assembler's settings in
# lockstep and real time; the keep-all reader QoS.
ev4wd_add_gtest(test_recorder test_record_intake.cpp)
target_link_libraries(test_recorder PRIVATE ev4wd_recorder)
