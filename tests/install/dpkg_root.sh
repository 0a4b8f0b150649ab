#!/usr/bin/env bash
# Installs a .deb with dpkg into a throwaway root and checks what its maintainer scripts did; run it under
# `unshare -m --propagation private` (tests/install/test_deb.py does): every mount below lives only in that mount
# namespace. The root is this host copy-on-write: overlays of /usr, /etc and /var/lib/dpkg (the host's packages are
# installed there too, so the package's Depends are checked for real, and what dpkg and the scripts write lands in
# the upper layers, never on the host).
#
#   dpkg_root.sh DEB WORKDIR UNITDIR    (UNITDIR: the release's system unit directory the package installs into)
set -euo pipefail
deb=$1
work=$2
unitdir=$3
r=$work/root

fail() {
  echo "FAIL: $*"
  exit 1
}

# A step of the root's setup that this machine may not permit (containers): exit 77, the caller's skip.
permitted() {
  local err
  if ! err=$("$@" 2>&1); then
    echo "SKIP: not permitted here: $* ($err)"
    exit 77
  fi
}

mkdir -p "$r"/{usr,etc,dev,proc,tmp,run,opt,var/lib/dpkg,var/log,var/cache,var/tmp}
for d in bin sbin lib lib64; do
  if [ -L "/$d" ]; then ln -s "$(readlink "/$d")" "$r/$d"; fi
done
chmod 1777 "$r/tmp" "$r/var/tmp"
for layer in usr etc dpkg; do mkdir -p "$work/upper-$layer" "$work/work-$layer"; done
permitted mount -t overlay overlay -o "lowerdir=/usr,upperdir=$work/upper-usr,workdir=$work/work-usr" "$r/usr"
permitted mount -t overlay overlay -o "lowerdir=/etc,upperdir=$work/upper-etc,workdir=$work/work-etc" "$r/etc"
permitted mount -t overlay overlay \
  -o "lowerdir=/var/lib/dpkg,upperdir=$work/upper-dpkg,workdir=$work/work-dpkg" "$r/var/lib/dpkg"
permitted mount --bind /dev "$r/dev"
permitted mount -t proc proc "$r/proc"
permitted chroot "$r" /bin/true
echo "root: $r (overlays of /usr, /etc, /var/lib/dpkg)"

dpkg --root="$r" --log=/dev/null -i "$deb" || fail "dpkg -i (its Depends must be installed on this host)"
[ "$(dpkg --root="$r" -s ev4wd | sed -n 's/^Status: //p')" = "install ok installed" ] || fail "ev4wd not installed"

# postinst: the system user and its directories.
entry=$(chroot "$r" getent passwd ev4wd) || fail "no ev4wd user after postinst"
uid=$(echo "$entry" | cut -d: -f3)
[ "$uid" -lt 1000 ] || fail "ev4wd is not a system user (uid $uid)"
echo "$entry" | grep -q ':/usr/sbin/nologin$\|:/bin/false$' || fail "ev4wd has a login shell: $entry"
for d in /var/log/ev4wd /var/lib/ev4wd; do
  [ "$(chroot "$r" stat -c '%U:%G %a' "$d")" = "ev4wd:ev4wd 750" ] || fail "$d: $(chroot "$r" stat -c '%U:%G %a' "$d")"
done
echo "postinst: system user $entry; /var/log/ev4wd and /var/lib/ev4wd ev4wd:ev4wd 750"

# The conffiles dpkg registered.
n=$(dpkg --root="$r" -s ev4wd | sed -n '/^Conffiles:/,/^[A-Z]/p' | grep -c '^ /etc/ev4wd/')
[ "$n" -ge 8 ] || fail "dpkg registered $n conffiles"
echo "dpkg: $n conffiles registered"

# The installed units verify in the root (the host's systemd units are in it through the /usr overlay).
units=()
for f in "$r$unitdir"/ev4wd*; do
  n=$(basename "$f")
  case "$n" in
    *@.service) for w in fl fr rl rr; do units+=("$unitdir/${n/@./@$w.}"); done ;;
    *) units+=("$unitdir/$n") ;;
  esac
done
out=$(systemd-analyze verify --root="$r" "${units[@]}" 2>&1) || fail "systemd-analyze verify: $out"
[ -z "$out" ] || fail "systemd-analyze verify: $out"
echo "systemd-analyze verify --root: ${#units[@]} installed units verify"

# Upgrade (the same version again): a local edit of a conffile is kept.
echo '# edited on this vehicle' >>"$r/etc/ev4wd/service.toml"
dpkg --root="$r" --log=/dev/null --force-confold -i "$deb" >/dev/null || fail "dpkg -i again (upgrade)"
grep -q '^# edited on this vehicle$' "$r/etc/ev4wd/service.toml" || fail "the upgrade replaced an edited conffile"
[ "$(chroot "$r" getent passwd ev4wd)" = "$entry" ] || fail "the upgrade changed the ev4wd user"
echo "upgrade: the edited /etc/ev4wd/service.toml kept, the user unchanged"

# Remove, then purge.
dpkg --root="$r" --log=/dev/null -r ev4wd >/dev/null || fail "dpkg -r"
[ ! -e "$r/opt/ev4wd/bin/ev4wd-plant" ] || fail "dpkg -r left the executables"
[ -e "$r/etc/ev4wd/service.toml" ] || fail "dpkg -r removed a conffile"
dpkg --root="$r" --log=/dev/null -P ev4wd >/dev/null || fail "dpkg -P"
[ ! -e "$r/etc/ev4wd/service.toml" ] || fail "purge left /etc/ev4wd/service.toml"
[ ! -e "$r/var/log/ev4wd" ] && [ ! -e "$r/var/lib/ev4wd" ] || fail "purge left /var/log/ev4wd or /var/lib/ev4wd"
echo "remove keeps /etc/ev4wd, purge removes it and /var/log/ev4wd, /var/lib/ev4wd"
echo "OK"
