# The rooms' include rules (docs/architecture.md, "Rooms and what each may include"): common/ includes nothing from
# services/ or tools/, a service nothing of another service's, a tool nothing of a service's. The check is tested
# on a tree made to break each rule.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME Layout.IncludeRules
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.py ${PROJECT_SOURCE_DIR})
add_test(NAME Layout.IncludeRulesCatchEveryKindOfOffence
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.py --self-test)
set_tests_properties(Layout.IncludeRules Layout.IncludeRulesCatchEveryKindOfOffence PROPERTIES LABELS unit TIMEOUT 60)
