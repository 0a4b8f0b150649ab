# Run by `cmake --install` (install(SCRIPT) in cmake/Install.cmake, after the install(CODE) that sets the ev4wd_*
# inputs below): what is installed where the prefix of this install decides (cmake/InstallLayout.cmake), which is
# only known now (`cmake --install BUILD --prefix P`). file(INSTALL) at the top level, as install() itself
# generates it: it honours DESTDIR and records every file in install_manifest.txt.
#   the default configuration  EV4WD_SYSCONFDIR (the package's conffiles when it is /etc/ev4wd)
#   the log and state folders  EV4WD_LOGDIR, EV4WD_STATEDIR
#   every unit of deploy/systemd, generated for this layout: X.in becomes X in EV4WD_UNITDIR, each @EV4WD_BINDIR@,
#   @EV4WD_SYSCONFDIR@, @EV4WD_LOGDIR@ and @EV4WD_STATEDIR@ replaced by the path this install uses
include("${ev4wd_source_dir}/cmake/InstallLayout.cmake")
ev4wd_install_layout("${CMAKE_INSTALL_PREFIX}" "${ev4wd_bindir}" "${ev4wd_sysconfdir}" "${ev4wd_localstatedir}"
                     "${ev4wd_release_unitdir}")
message(STATUS "ev4wd layout for the prefix ${CMAKE_INSTALL_PREFIX}: executables ${EV4WD_BINDIR}, configuration "
               "${EV4WD_SYSCONFDIR}, logs ${EV4WD_LOGDIR}, state ${EV4WD_STATEDIR}, units ${EV4WD_UNITDIR}")

# Default configuration: what the units' ExecStart and Environment lines read, and the other deployments' files.
file(INSTALL DESTINATION "${EV4WD_SYSCONFDIR}" TYPE FILE FILES ${ev4wd_config_files})
file(INSTALL DESTINATION "${EV4WD_SYSCONFDIR}" TYPE FILE RENAME cyclonedds.xml
     FILES "${ev4wd_source_dir}/deploy/cyclonedds/single-host.xml")
file(INSTALL DESTINATION "${EV4WD_SYSCONFDIR}/cyclonedds" TYPE FILE FILES ${ev4wd_dds_files})
file(INSTALL DESTINATION "${EV4WD_SYSCONFDIR}/params" TYPE FILE FILES ${ev4wd_param_files})
# RouDi's memory configuration (ev4wd-roudi.service: iox-roudi -c EV4WD_SYSCONFDIR/roudi.toml; generated, docs/dds.md).
file(INSTALL DESTINATION "${EV4WD_SYSCONFDIR}" TYPE FILE FILES "${ev4wd_source_dir}/deploy/iceoryx/roudi.toml")
file(INSTALL DESTINATION "${EV4WD_LOGDIR}" TYPE DIRECTORY FILES "")
file(INSTALL DESTINATION "${EV4WD_STATEDIR}" TYPE DIRECTORY FILES "")

# The units, generated into a folder of this install's own (DESTDIR and prefix: two installs from one build folder
# never share it), installed, and the folder removed.
string(MD5 ev4wd_units_key "$ENV{DESTDIR}|${CMAKE_INSTALL_PREFIX}")
set(ev4wd_units_stage "${ev4wd_binary_dir}/install-units-${ev4wd_units_key}")
file(REMOVE_RECURSE "${ev4wd_units_stage}")
set(ev4wd_units)
foreach(template ${ev4wd_unit_templates})
  get_filename_component(name "${template}" NAME)
  string(REGEX REPLACE "\\.in$" "" name "${name}")
  configure_file("${template}" "${ev4wd_units_stage}/${name}" @ONLY)
  list(APPEND ev4wd_units "${ev4wd_units_stage}/${name}")
endforeach()
file(INSTALL DESTINATION "${EV4WD_UNITDIR}" TYPE FILE FILES ${ev4wd_units})
file(REMOVE_RECURSE "${ev4wd_units_stage}")
