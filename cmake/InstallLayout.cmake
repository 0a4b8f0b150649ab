# The installed layout as a function of the install prefix (docs/deploy.md, "What is installed where"). Read by
# cmake/Install.cmake when configuring (the package's conffiles) and by `cmake --install` (cmake/InstallAtPrefix.cmake),
# where the prefix is the one of that install: `--prefix P` replaces the configured one then.
#
# ev4wd_install_layout(PREFIX BINDIR SYSCONFDIR LOCALSTATEDIR UNITDIR) sets, as absolute paths (without DESTDIR):
#   EV4WD_BINDIR      PREFIX/BINDIR
#   EV4WD_SYSCONFDIR  SYSCONFDIR/ev4wd   EV4WD_LOGDIR  LOCALSTATEDIR/log/ev4wd   EV4WD_STATEDIR  LOCALSTATEDIR/lib/ev4wd
#   EV4WD_UNITDIR     the systemd system unit directory
# BINDIR, SYSCONFDIR and LOCALSTATEDIR are GNUInstallDirs' (bin, etc, var): an absolute one is taken as it is, a
# relative one is under the prefix, except for the default prefix /opt/ev4wd, the package's: its configuration,
# logs and state are in /etc/ev4wd, /var/log/ev4wd and /var/lib/ev4wd (the FHS's places for a package's own
# folders; not GNUInstallDirs' /etc/opt/ev4wd, which the package has never used) and its units in UNITDIR, the
# release's unit directory. Under any other prefix P everything is under P: P/etc/ev4wd, P/var/log/ev4wd,
# P/var/lib/ev4wd, P/lib/systemd/system.
set(EV4WD_DEFAULT_PREFIX "/opt/ev4wd")

function(ev4wd_install_layout prefix bindir sysconfdir localstatedir unitdir)
  # A relative prefix (`--prefix DIR`) is where the files go from the current folder; the units need it absolute.
  cmake_path(ABSOLUTE_PATH prefix NORMALIZE)
  string(REGEX REPLACE "/$" "" prefix "${prefix}")  # "/" becomes "": the paths below begin with "/"
  if(prefix STREQUAL EV4WD_DEFAULT_PREFIX)
    set(fhs_root "")
    set(units "${unitdir}")
  else()
    set(fhs_root "${prefix}")
    set(units "${prefix}/lib/systemd/system")
  endif()
  if(IS_ABSOLUTE "${bindir}")
    set(EV4WD_BINDIR "${bindir}" PARENT_SCOPE)
  else()
    set(EV4WD_BINDIR "${prefix}/${bindir}" PARENT_SCOPE)
  endif()
  if(NOT IS_ABSOLUTE "${sysconfdir}")
    set(sysconfdir "${fhs_root}/${sysconfdir}")
  endif()
  if(NOT IS_ABSOLUTE "${localstatedir}")
    set(localstatedir "${fhs_root}/${localstatedir}")
  endif()
  set(EV4WD_SYSCONFDIR "${sysconfdir}/ev4wd" PARENT_SCOPE)
  set(EV4WD_LOGDIR "${localstatedir}/log/ev4wd" PARENT_SCOPE)
  set(EV4WD_STATEDIR "${localstatedir}/lib/ev4wd" PARENT_SCOPE)
  set(EV4WD_UNITDIR "${units}" PARENT_SCOPE)
endfunction()
