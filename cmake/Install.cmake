# Install rules and the Debian package (docs/deploy.md). The layout is the one the systemd units name:
#   /opt/ev4wd/bin/ev4wd-*        every executable (services, launcher, spy, sim, tools) and ev4wd-make-pki
#   /opt/ev4wd/share/ev4wd/       example maneuvers
#   /etc/ev4wd/                   default configuration (conffiles in the package): service.toml, lockstep.toml,
#                                 cyclonedds.xml (= single-host.xml), cyclonedds/*.xml, params/*.yaml, roudi.toml
#   UNITDIR/                      every unit in deploy/systemd: the release's system unit directory, as its
#                                 systemd.pc names it (/lib/systemd/system on Debian 12, /usr/lib/systemd/system on
#                                 Debian 13, whose merged /usr makes /lib an alias a package must not ship into)
#   /var/log/ev4wd, /var/lib/ev4wd  logs and state (the package gives them to the ev4wd system user)
# `cmake --install build` installs there (DESTDIR=... for a staging root); `cpack --config build/CPackConfig.cmake`
# (or the `package` target) builds build/ev4wd_VERSION_ARCH.deb.

# Absolute destinations, whatever CMAKE_INSTALL_PREFIX says (a build folder configured before these rules has
# /usr/local there): the units name these paths. `DESTDIR=ROOT cmake --install build` stages them under ROOT.
set(EV4WD_INSTALL_PREFIX "/opt/ev4wd" CACHE PATH "Install prefix (the systemd units run /opt/ev4wd/bin)")
set(EV4WD_INSTALL_SYSCONFDIR "/etc/ev4wd" CACHE PATH "Default configuration (the systemd units read /etc/ev4wd)")
find_package(PkgConfig QUIET)
set(ev4wd_release_unitdir "")
if(PkgConfig_FOUND)
  pkg_get_variable(ev4wd_release_unitdir systemd systemdsystemunitdir)
endif()
if(ev4wd_release_unitdir STREQUAL "")
  set(ev4wd_release_unitdir "/lib/systemd/system")
  message(STATUS "ev4wd: no systemd.pc (Debian 13: systemd-dev); units go to ${ev4wd_release_unitdir}")
endif()
set(EV4WD_INSTALL_UNITDIR "${ev4wd_release_unitdir}" CACHE PATH "systemd system unit directory")
set(EV4WD_INSTALL_LOGDIR "/var/log/ev4wd" CACHE PATH "Log directory of the services")
set(EV4WD_INSTALL_STATEDIR "/var/lib/ev4wd" CACHE PATH "State directory (the recorder's output)")
if(NOT EV4WD_INSTALL_PREFIX STREQUAL "/opt/ev4wd" OR NOT EV4WD_INSTALL_SYSCONFDIR STREQUAL "/etc/ev4wd")
  message(WARNING "ev4wd: the systemd units in deploy/systemd run /opt/ev4wd/bin with /etc/ev4wd; installing to "
                  "${EV4WD_INSTALL_PREFIX} and ${EV4WD_INSTALL_SYSCONFDIR} needs edited units")
endif()

# Every executable target named ev4wd-* of services/ and tools/ (a new service or tool is installed without an edit
# here; tests/ and bench/ are not installed).
function(ev4wd_collect_executables dir out)
  set(found)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t ${targets})
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "EXECUTABLE" AND t MATCHES "^ev4wd-")
      list(APPEND found ${t})
    endif()
  endforeach()
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub ${subdirs})
    ev4wd_collect_executables(${sub} more)
    list(APPEND found ${more})
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()
ev4wd_collect_executables(${PROJECT_SOURCE_DIR}/services services_exes)
ev4wd_collect_executables(${PROJECT_SOURCE_DIR}/tools tools_exes)
set(EV4WD_INSTALL_TARGETS ${services_exes} ${tools_exes})
list(SORT EV4WD_INSTALL_TARGETS)
# As built (install(PROGRAMS), not install(TARGETS)): the executables link ev4wd's libraries statically, and their
# only RUNPATH is a Debian system directory that a dependency's pkg-config names (hdf5, through matio), which
# CMake's install-time RPATH rewrite cannot handle.
foreach(target ${EV4WD_INSTALL_TARGETS})
  install(PROGRAMS $<TARGET_FILE:${target}> DESTINATION ${EV4WD_INSTALL_PREFIX}/bin)
endforeach()
install(PROGRAMS ${PROJECT_SOURCE_DIR}/deploy/security/make-pki DESTINATION ${EV4WD_INSTALL_PREFIX}/bin
        RENAME ev4wd-make-pki)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/maneuvers DESTINATION ${EV4WD_INSTALL_PREFIX}/share/ev4wd)

# Every unit file in deploy/systemd (matched when installing: a unit added there is installed too).
install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/systemd/ DESTINATION ${EV4WD_INSTALL_UNITDIR}
        FILES_MATCHING PATTERN "*.service" PATTERN "*.target" PATTERN "*.socket" PATTERN "*.timer" PATTERN "*.path")

# Default configuration: what the units' ExecStart and Environment lines read, and the other deployments' files.
file(GLOB EV4WD_CONFIG_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/deploy/config/*.toml)
file(GLOB EV4WD_DDS_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/deploy/cyclonedds/*.xml)
file(GLOB EV4WD_PARAM_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/deploy/params/*.yaml)
install(FILES ${EV4WD_CONFIG_FILES} DESTINATION ${EV4WD_INSTALL_SYSCONFDIR})
install(FILES ${PROJECT_SOURCE_DIR}/deploy/cyclonedds/single-host.xml DESTINATION ${EV4WD_INSTALL_SYSCONFDIR}
        RENAME cyclonedds.xml)
install(FILES ${EV4WD_DDS_FILES} DESTINATION ${EV4WD_INSTALL_SYSCONFDIR}/cyclonedds)
install(FILES ${EV4WD_PARAM_FILES} DESTINATION ${EV4WD_INSTALL_SYSCONFDIR}/params)
# RouDi's memory configuration (ev4wd-roudi.service: iox-roudi -c /etc/ev4wd/roudi.toml; generated, docs/dds.md).
install(FILES ${PROJECT_SOURCE_DIR}/deploy/iceoryx/roudi.toml DESTINATION ${EV4WD_INSTALL_SYSCONFDIR})
install(DIRECTORY DESTINATION ${EV4WD_INSTALL_LOGDIR})
install(DIRECTORY DESTINATION ${EV4WD_INSTALL_STATEDIR})

# The Debian package.
set(conffiles "${EV4WD_INSTALL_SYSCONFDIR}/cyclonedds.xml\n${EV4WD_INSTALL_SYSCONFDIR}/roudi.toml\n")
foreach(f ${EV4WD_CONFIG_FILES})
  get_filename_component(n ${f} NAME)
  string(APPEND conffiles "${EV4WD_INSTALL_SYSCONFDIR}/${n}\n")
endforeach()
foreach(f ${EV4WD_DDS_FILES})
  get_filename_component(n ${f} NAME)
  string(APPEND conffiles "${EV4WD_INSTALL_SYSCONFDIR}/cyclonedds/${n}\n")
endforeach()
foreach(f ${EV4WD_PARAM_FILES})
  get_filename_component(n ${f} NAME)
  string(APPEND conffiles "${EV4WD_INSTALL_SYSCONFDIR}/params/${n}\n")
endforeach()
set(EV4WD_DEBIAN_DIR ${CMAKE_BINARY_DIR}/debian)
file(WRITE ${EV4WD_DEBIAN_DIR}/conffiles "${conffiles}")
foreach(script postinst prerm postrm)
  file(COPY ${PROJECT_SOURCE_DIR}/deploy/debian/${script} DESTINATION ${EV4WD_DEBIAN_DIR}
       FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
endforeach()

# Packaging packages what is built: cpack (and `install`) never start a build, so that packaging beside running tests
# cannot relink an executable under them.
set(CMAKE_SKIP_INSTALL_ALL_DEPENDENCY ON)
set(CPACK_GENERATOR "DEB")
set(CPACK_PACKAGE_NAME "ev4wd")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "ev4wd maintainers <ev4wd@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "torque allocation for 4-wheel independently driven EVs, as DDS services")
set(CPACK_PACKAGE_DESCRIPTION
    "The ev4wd services (plant, motion, allocator, wheels, recorder) over Eclipse Cyclone DDS, their launcher, the "
    "spy, the simulator and tools in /opt/ev4wd/bin; systemd units (ev4wd.target); default configuration in "
    "/etc/ev4wd.")
set(CPACK_PACKAGING_INSTALL_PREFIX "/")
# Built for the release it is built on: its Depends are that release's library packages (shlibdeps; Debian 13
# renamed many for 64-bit time), so the Debian revision names the release (ev4wd_0.1.0-1+deb12_amd64.deb).
set(ev4wd_debian_release "")
if(EXISTS /etc/os-release)
  file(STRINGS /etc/os-release ev4wd_os_id REGEX "^ID=")
  file(STRINGS /etc/os-release ev4wd_os_version REGEX "^VERSION_ID=")
  string(REGEX REPLACE "^VERSION_ID=\"?([0-9]+)\"?$" "\\1" ev4wd_os_version "${ev4wd_os_version}")
  if(ev4wd_os_id STREQUAL "ID=debian" AND ev4wd_os_version MATCHES "^[0-9]+$")
    set(ev4wd_debian_release "+deb${ev4wd_os_version}")
  endif()
endif()
set(CPACK_DEBIAN_PACKAGE_RELEASE "1${ev4wd_debian_release}")
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION "misc")
set(CPACK_DEBIAN_PACKAGE_PRIORITY "optional")
# Depends: the Debian runtime libraries the executables link (dpkg-shlibdeps), and what the maintainer scripts
# and units use.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "adduser, systemd, iceoryx")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "openssl")
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA
    "${EV4WD_DEBIAN_DIR}/conffiles;${EV4WD_DEBIAN_DIR}/postinst;${EV4WD_DEBIAN_DIR}/prerm;${EV4WD_DEBIAN_DIR}/postrm")
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION TRUE)
include(CPack)
