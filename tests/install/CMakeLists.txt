# Install and deployment tests (Python 3, standard library only); docs/deploy.md.
# - Install.*: the installed tree (DESTDIR, or another prefix: nothing written outside it) and the Debian package:
#   units verify, the installed services run. Each test that runs `cmake --install` holds ev4wd_install_manifest:
#   the install rewrites the build folder's install_manifest.txt, which test_prefix.py reads.
# - AcrossHosts.*: the system split over network namespaces (root; skipped with the reason otherwise). Real time:
#   the machine to itself (RUN_SERIAL).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
set(here ${CMAKE_CURRENT_SOURCE_DIR})

add_test(NAME Install.DestdirUnitsVerifyAndServicesReproduceTheSimulator
         COMMAND ${Python3_EXECUTABLE} ${here}/test_install.py ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Install.DestdirUnitsVerifyAndServicesReproduceTheSimulator PROPERTIES
                     RESOURCE_LOCK "ev4wd_processes;ev4wd_install_manifest" TIMEOUT 300 SKIP_RETURN_CODE 77)

add_test(NAME Install.InstalledServicesRunInRealTimeWithTheUnitsConfiguration
         COMMAND ${Python3_EXECUTABLE} ${here}/test_install.py ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} --realtime)
set_tests_properties(Install.InstalledServicesRunInRealTimeWithTheUnitsConfiguration PROPERTIES
                     RUN_SERIAL TRUE TIMEOUT 300 SKIP_RETURN_CODE 77)

add_test(NAME Install.PrefixReceivesEverythingAndItsUnitsRunItsBin
         COMMAND ${Python3_EXECUTABLE} ${here}/test_prefix.py ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Install.PrefixReceivesEverythingAndItsUnitsRunItsBin PROPERTIES TIMEOUT 300
                     RESOURCE_LOCK ev4wd_install_manifest)

add_test(NAME Install.DefaultPrefixUnderDestdirIsThePackageLayout
         COMMAND ${Python3_EXECUTABLE} ${here}/test_prefix.py ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} --destdir)
set_tests_properties(Install.DefaultPrefixUnderDestdirIsThePackageLayout PROPERTIES TIMEOUT 300
                     SKIP_RETURN_CODE 77 RESOURCE_LOCK ev4wd_install_manifest)

add_test(NAME Install.MultiHostUnitsPerHostVerify
         COMMAND ${Python3_EXECUTABLE} ${here}/test_hosts.py ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(Install.MultiHostUnitsPerHostVerify PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
                     RESOURCE_LOCK ev4wd_install_manifest)

add_test(NAME Install.DebianPackageContentsAndControl
         COMMAND ${Python3_EXECUTABLE} ${here}/test_deb.py ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR})
# Each builds the package with cpack from this build folder: one at a time.
set_tests_properties(Install.DebianPackageContentsAndControl PROPERTIES TIMEOUT 300 SKIP_RETURN_CODE 77
                     RESOURCE_LOCK ev4wd_cpack)

add_test(NAME Install.DebianPackageInstallsWithDpkgInAThrowawayRoot
         COMMAND ${Python3_EXECUTABLE} ${here}/test_deb.py ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} --dpkg-root)
set_tests_properties(Install.DebianPackageInstallsWithDpkgInAThrowawayRoot PROPERTIES TIMEOUT 300
                     SKIP_RETURN_CODE 77 RESOURCE_LOCK ev4wd_cpack)

add_test(NAME AcrossHosts.NamespacesLockstepAndWheelLinkDown
         COMMAND ${Python3_EXECUTABLE} ${here}/test_netns.py ${CMAKE_BINARY_DIR}/bin ${PROJECT_SOURCE_DIR})
set_tests_properties(AcrossHosts.NamespacesLockstepAndWheelLinkDown PROPERTIES
                     RUN_SERIAL TRUE TIMEOUT 300 SKIP_RETURN_CODE 77)
