# Install rules and the Debian package (docs/deploy.md). Every destination follows the install prefix:
# `cmake --install build --prefix P` (or a build folder configured with -DCMAKE_INSTALL_PREFIX=P) writes under P only,
# `DESTDIR=ROOT cmake --install build` under ROOT. The default prefix is /opt/ev4wd, the package's layout:
#   /opt/ev4wd/bin/ev4wd-*        every executable (services, launcher, spy, sim, tools) and ev4wd-make-pki
#   /opt/ev4wd/share/ev4wd/       example maneuvers
#   /etc/ev4wd/                   default configuration (conffiles in the package): service.toml, lockstep.toml,
#                                 cyclonedds.xml (= single-host.xml), cyclonedds/*.xml, params/*.yaml, roudi.toml
#   UNITDIR/                      every unit of deploy/systemd: the release's system unit directory, as its
#                                 systemd.pc names it (/lib/systemd/system on Debian 12, /usr/lib/systemd/system on
#                                 Debian 13, whose merged /usr makes /lib an alias a package must not ship into)
#   /var/log/ev4wd, /var/lib/ev4wd  logs and state (the package gives them to the ev4wd system user)
# Under another prefix P: P/bin, P/share/ev4wd, P/etc/ev4wd, P/lib/systemd/system, P/var/log/ev4wd, P/var/lib/ev4wd
# (cmake/InstallLayout.cmake; GNUInstallDirs' CMAKE_INSTALL_BINDIR, _DATADIR, _SYSCONFDIR and _LOCALSTATEDIR are
# honoured). The units are generated at install time for the layout of that install (deploy/systemd/*.in: ExecStart
# runs PREFIX's bin, the configuration, log and state paths are the ones installed). `cpack --config
# build/CPackConfig.cmake` (or the `package` target) builds build/ev4wd_VERSION_ARCH.deb, whose prefix is always
# /opt/ev4wd, whatever the build folder's.

# The default prefix is the package's (CMake's own is /usr/local); a prefix given with -DCMAKE_INSTALL_PREFIX
# stays. A build folder configured when the destinations were absolute (its cache holds EV4WD_INSTALL_PREFIX beside
# CMake's default /usr/local) moves to /opt/ev4wd too, where it used to install.
include(${CMAKE_CURRENT_LIST_DIR}/InstallLayout.cmake)
if(CMAKE_INSTALL_PREFIX_INITIALIZED_TO_DEFAULT
   OR (DEFINED CACHE{EV4WD_INSTALL_PREFIX} AND CMAKE_INSTALL_PREFIX STREQUAL "/usr/local"))
  set(CMAKE_INSTALL_PREFIX "${EV4WD_DEFAULT_PREFIX}" CACHE PATH
      "Install prefix (default ${EV4WD_DEFAULT_PREFIX}, the Debian package's)" FORCE)
endif()
foreach(gone EV4WD_INSTALL_PREFIX EV4WD_INSTALL_SYSCONFDIR EV4WD_INSTALL_LOGDIR EV4WD_INSTALL_STATEDIR)
  unset(${gone} CACHE)
endforeach()
include(GNUInstallDirs)
find_package(PkgConfig QUIET)
set(ev4wd_release_unitdir "")
if(PkgConfig_FOUND)
  pkg_get_variable(ev4wd_release_unitdir systemd systemdsystemunitdir)
endif()
if(ev4wd_release_unitdir STREQUAL "")
  set(ev4wd_release_unitdir "/lib/systemd/system")
  message(STATUS "ev4wd: no systemd.pc (Debian 13: systemd-dev); units go to ${ev4wd_release_unitdir}")
endif()
set(EV4WD_INSTALL_UNITDIR "${ev4wd_release_unitdir}" CACHE PATH
    "systemd system unit directory of the prefix /opt/ev4wd (another prefix P: P/lib/systemd/system)")
# The package's layout (its conffiles below), and the configured prefix's, for the record.
ev4wd_install_layout("${EV4WD_DEFAULT_PREFIX}" "${CMAKE_INSTALL_BINDIR}" "${CMAKE_INSTALL_SYSCONFDIR}"
                     "${CMAKE_INSTALL_LOCALSTATEDIR}" "${EV4WD_INSTALL_UNITDIR}")
set(ev4wd_package_sysconfdir "${EV4WD_SYSCONFDIR}")
ev4wd_install_layout("${CMAKE_INSTALL_PREFIX}" "${CMAKE_INSTALL_BINDIR}" "${CMAKE_INSTALL_SYSCONFDIR}"
                     "${CMAKE_INSTALL_LOCALSTATEDIR}" "${EV4WD_INSTALL_UNITDIR}")
message(STATUS "ev4wd: cmake --install writes ${EV4WD_BINDIR}, ${EV4WD_SYSCONFDIR}, ${EV4WD_UNITDIR}, "
               "${EV4WD_LOGDIR}, ${EV4WD_STATEDIR} (--prefix P at install time: under P)")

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
  install(PROGRAMS $<TARGET_FILE:${target}> DESTINATION ${CMAKE_INSTALL_BINDIR})
endforeach()
install(PROGRAMS ${PROJECT_SOURCE_DIR}/deploy/security/make-pki DESTINATION ${CMAKE_INSTALL_BINDIR}
        RENAME ev4wd-make-pki)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/deploy/maneuvers DESTINATION ${CMAKE_INSTALL_DATADIR}/ev4wd)

# The configuration, the log and state folders and the units: where the prefix of the install puts them, decided
# when installing (cmake/InstallAtPrefix.cmake). Every file of deploy/systemd is a unit's template (a unit added
# there is installed too).
file(GLOB EV4WD_CONFIG_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/deploy/config/*.toml)
file(GLOB EV4WD_DDS_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/deploy/cyclonedds/*.xml)
file(GLOB EV4WD_PARAM_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/deploy/params/*.yaml)
file(GLOB EV4WD_UNIT_TEMPLATES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/deploy/systemd/*.in)
install(CODE "set(ev4wd_source_dir [[${PROJECT_SOURCE_DIR}]])
set(ev4wd_binary_dir [[${CMAKE_BINARY_DIR}]])
set(ev4wd_bindir [[${CMAKE_INSTALL_BINDIR}]])
set(ev4wd_sysconfdir [[${CMAKE_INSTALL_SYSCONFDIR}]])
set(ev4wd_localstatedir [[${CMAKE_INSTALL_LOCALSTATEDIR}]])
set(ev4wd_release_unitdir [[${EV4WD_INSTALL_UNITDIR}]])
set(ev4wd_config_files [[${EV4WD_CONFIG_FILES}]])
set(ev4wd_dds_files [[${EV4WD_DDS_FILES}]])
set(ev4wd_param_files [[${EV4WD_PARAM_FILES}]])
set(ev4wd_unit_templates [[${EV4WD_UNIT_TEMPLATES}]])")
install(SCRIPT ${CMAKE_CURRENT_LIST_DIR}/InstallAtPrefix.cmake)

# The Debian package: the default prefix's layout, whatever the build folder's prefix (CPack installs with
# CMAKE_INSTALL_PREFIX = CPACK_PACKAGING_INSTALL_PREFIX and DESTDIR its staging folder).
set(conffiles "${ev4wd_package_sysconfdir}/cyclonedds.xml\n${ev4wd_package_sysconfdir}/roudi.toml\n")
foreach(f ${EV4WD_CONFIG_FILES})
  get_filename_component(n ${f} NAME)
  string(APPEND conffiles "${ev4wd_package_sysconfdir}/${n}\n")
endforeach()
foreach(f ${EV4WD_DDS_FILES})
  get_filename_component(n ${f} NAME)
  string(APPEND conffiles "${ev4wd_package_sysconfdir}/cyclonedds/${n}\n")
endforeach()
foreach(f ${EV4WD_PARAM_FILES})
  get_filename_component(n ${f} NAME)
  string(APPEND conffiles "${ev4wd_package_sysconfdir}/params/${n}\n")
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
set(CPACK_PACKAGING_INSTALL_PREFIX "${EV4WD_DEFAULT_PREFIX}")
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
