#!/usr/bin/env bash
# The Debian package end to end, on this machine (CI's is fresh: a clean-machine stand-in):
#   1. scripts/package.sh builds it (one command); its size and the time of the step.
#   2. lintian: no errors (warnings are printed; docs/packaging.md lists them and why).
#   3. dpkg -i: postinst makes the user, /var/lib/startrack, and (startrackd --prepare) the
#      catalog and the pattern database, saying so; the files land where the units say.
#   4. The installed programs with the installed defaults: `startrack solve --help` names
#      /var/lib/startrack/patterns.stpdb, `startrack monitor --help` runs the helper
#      executable from /usr/bin, `startrackd --check-config` (no options) is valid.
#   5. systemd-analyze verify (no output at all) and security --offline=true (exposure <= 1.5)
#      on the installed startrackd.service and startrackd@.service.
#   6. dpkg -r: programs go, conffiles and /var/lib/startrack (a calibration) stay.
#   7. dpkg --purge: /etc/startrack goes, the rebuildable state goes, calibrations stay.
# At the end the machine is as before: the package purged, /var/lib/startrack and the user
# startrack removed when the test made them.
#
# It installs a package system-wide, so it runs only when asked: STARTRACK_TEST_INSTALL_PACKAGE=1
# (.ci/run does; else exit 77, ctest's "skipped"). Needs root and a machine without startrack
# installed. Usage: package_test.sh SOURCE_DIR BUILD_DIR
set -euo pipefail
source_dir="$1"
build_dir="$2"
readonly max_exposure="1.5"

if [[ "${STARTRACK_TEST_INSTALL_PACKAGE:-}" != 1 ]]; then
  echo "SKIPPED: installs the package on this machine; run with STARTRACK_TEST_INSTALL_PACKAGE=1"
  exit 77
fi
fail() {
  echo "FAIL: $*" >&2
  exit 1
}
[[ "$(id -u)" == 0 ]] || fail "needs root (dpkg -i)"
if dpkg-query -W -f='${db:Status-Status}' startrack 2>/dev/null | grep -qv '^not-installed$'; then
  fail "a startrack package is already on this machine; the test would replace it (dpkg --purge startrack first)"
fi
[[ ! -e /var/lib/startrack && ! -e /etc/startrack ]] ||
  fail "/var/lib/startrack or /etc/startrack exists already; the test could not restore it"
user_existed=0
getent passwd startrack >/dev/null && user_existed=1

# dpkg refuses at once while another process holds its lock (an apt-get elsewhere): retry.
dpkg_retry() {
  local attempt out
  for attempt in $(seq 1 60); do
    if out="$(dpkg "$@" 2>&1)"; then
      printf '%s\n' "$out"
      return 0
    fi
    if ! grep -q 'lock' <<<"$out"; then
      printf '%s\n' "$out" >&2
      return 1
    fi
    sleep 5
  done
  printf '%s\n' "$out" >&2
  return 1
}

restore() {
  if dpkg-query -W -f='${db:Status-Status}' startrack 2>/dev/null | grep -qv '^not-installed$'; then
    dpkg_retry --purge startrack >/dev/null || echo "restore: dpkg --purge startrack failed" >&2
  fi
  rm -rf /var/lib/startrack /etc/startrack
  if [[ "$user_existed" == 0 ]] && getent passwd startrack >/dev/null; then
    userdel startrack 2>/dev/null || true
    getent group startrack >/dev/null && groupdel startrack 2>/dev/null || true
  fi
}
trap restore EXIT
step() { echo "=== $* ($(date -u +%H:%M:%S))"; }
seconds() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(seconds)" 'BEGIN { printf "%.1f", b - a }'; }

# ---------------------------------------------------------------- 1. build
step "1. scripts/package.sh (BUILD_DIR=$build_dir)"
t0="$(seconds)"
deb="$(BUILD_DIR="$build_dir" "$source_dir/scripts/package.sh" | tail -n 1)"
[[ -f "$deb" ]] || fail "scripts/package.sh printed no package file ($deb)"
echo "package: $deb, $(stat -c %s "$deb") bytes, built in $(elapsed "$t0") s"
dpkg-deb --info "$deb" | sed -n '/Package:/,$p'
contents="$(dpkg-deb --contents "$deb")"
for path in ./usr/bin/startrack ./usr/bin/startrack-calibrate ./usr/bin/startrack-monitor \
  ./usr/bin/startrack-fakecam ./usr/bin/startrack-status ./usr/bin/startrack-calibration \
  ./usr/sbin/startrackd ./lib/systemd/system/startrackd.service \
  ./lib/systemd/system/startrackd@.service ./usr/lib/sysusers.d/startrack.conf \
  ./usr/lib/tmpfiles.d/startrack.conf ./etc/startrack/startrackd.yaml \
  ./etc/startrack/cyclonedds.xml ./usr/share/doc/startrack/operations.md \
  ./usr/share/doc/startrack/copyright ./usr/share/doc/startrack/changelog.gz \
  ./usr/share/man/man1/startrack.1.gz ./usr/share/man/man8/startrackd.8.gz \
  ./usr/share/bash-completion/completions/startrack ./usr/share/bash-completion/completions/startrackd; do
  grep -q " $path\$" <<<"$contents" || fail "the package lacks $path"
done
depends="$(dpkg-deb --field "$deb" Depends)"
echo "Depends: $depends"
for library in libc6 libstdc++6 libddsc0debian libyaml-cpp0.7 libsystemd0 stellarium-data systemd; do
  grep -q "$library" <<<"$depends" || fail "Depends: lacks $library (dpkg-shlibdeps): $depends"
done

# ---------------------------------------------------------------- 2. lintian
step "2. lintian"
t0="$(seconds)"
lintian_out="$(lintian --fail-on error --tag-display-limit 0 "$deb" 2>&1)" || {
  printf '%s\n' "$lintian_out"
  fail "lintian found errors"
}
printf '%s\n' "${lintian_out:-(no tags)}"
echo "lintian: $(grep -c '^E:' <<<"$lintian_out" || true) errors, $(grep -c '^W:' <<<"$lintian_out" || true) warnings ($(elapsed "$t0") s)"

# ---------------------------------------------------------------- 3. dpkg -i
step "3. dpkg -i"
t0="$(seconds)"
install_out="$(dpkg_retry -i "$deb" 2>&1)" || fail "dpkg -i failed"
printf '%s\n' "$install_out"
echo "installed in $(elapsed "$t0") s"
grep -q 'first start: catalog /var/lib/startrack/catalog.stcat: built' <<<"$install_out" ||
  grep -q 'catalog /var/lib/startrack/catalog.stcat: built' <<<"$install_out" ||
  fail "postinst did not say it built the catalog"
grep -q 'database /var/lib/startrack/patterns.stpdb: built for FOV 8.00..12.00 deg' <<<"$install_out" ||
  fail "postinst did not say it built the 10 deg sensor's database"
getent passwd startrack >/dev/null || fail "no user startrack after installation"
[[ "$(stat -c '%U:%G %a' /var/lib/startrack)" == "startrack:startrack 750" ]] ||
  fail "/var/lib/startrack is $(stat -c '%U:%G %a' /var/lib/startrack), not startrack:startrack 750"
[[ "$(stat -c '%U' /var/lib/startrack/patterns.stpdb)" == startrack ]] ||
  fail "the pattern database does not belong to startrack"
conffiles="$(dpkg-query -W -f='${Conffiles}\n' startrack)"
for conffile in /etc/startrack/startrackd.yaml /etc/startrack/cyclonedds.xml \
  /etc/startrack/sensors/wide-10deg.yaml; do
  grep -q " $conffile " <<<"$conffiles" || fail "$conffile is not a conffile: $conffiles"
done
# The unit's Documentation= names installed things.
doc_line="$(grep '^Documentation=' /lib/systemd/system/startrackd.service)"
for doc in ${doc_line#Documentation=}; do
  case "$doc" in
    file:*) [[ -f "${doc#file:}" ]] || fail "Documentation= names ${doc#file:}, not installed" ;;
    man:*) page="${doc#man:}" && name="${page%%(*}" && section="${page//[^0-9]/}" &&
      [[ -f "/usr/share/man/man$section/$name.$section.gz" ]] || fail "Documentation= names $doc, not installed" ;;
  esac
done

# ---------------------------------------------------------------- 4. installed defaults
step "4. the installed programs with their installed defaults"
(
  unset STARTRACK_STATE_DIR
  cd /
  # The help texts are captured first: `grep -q` leaves at the first match, and a help longer
  # than one stdio buffer then dies of SIGPIPE, which pipefail would count as a failure.
  help="$(startrack solve --help)"
  grep -q '/var/lib/startrack/patterns.stpdb' <<<"$help" ||
    fail "startrack solve --help does not name /var/lib/startrack/patterns.stpdb"
  help="$(startrack monitor --help)"
  grep -q -- '--sensor-id' <<<"$help" ||
    fail "startrack monitor does not run /usr/bin/startrack-monitor"
  help="$(startrack status --help)"
  grep -q -- '--wait' <<<"$help" ||
    fail "startrack status does not run /usr/bin/startrack-status"
  check="$(runuser -u startrack -- startrackd --check-config 2>&1)" ||
    fail "startrackd --check-config with the installed defaults: $check"
  echo "$check"
  grep -q 'configuration /etc/startrack/startrackd.yaml is valid' <<<"$check" ||
    fail "unexpected --check-config output: $check"
  # Bash completion: the subcommands and options come from the installed programs' --help.
  words="$(bash -c 'source /usr/share/bash-completion/completions/startrack &&
    _startrack_help_words startrack db build | tr "\n" " "')"
  grep -q -- '--fov-min' <<<"$words" || fail "completion of 'startrack db build': $words"
  bash -n /usr/share/bash-completion/completions/startrackd || fail "startrackd completion: syntax"
  # The first-start step is a no-op now, and says so.
  prepared="$(runuser -u startrack -- startrackd --prepare 2>&1)"
  grep -q 'database /var/lib/startrack/patterns.stpdb: present, kept' <<<"$prepared" ||
    fail "a second --prepare did not keep the database: $prepared"
)

# ---------------------------------------------------------------- 5. systemd-analyze
step "5. systemd-analyze verify and security on the installed units"
for unit in startrackd.service startrackd@.service; do
  path="/lib/systemd/system/$unit"
  verify_err="$(systemd-analyze verify --man=no "$path" 2>&1 >/dev/null)" ||
    fail "systemd-analyze verify $unit: $verify_err"
  [[ -z "$verify_err" ]] || fail "systemd-analyze verify $unit complained: $verify_err"
  exposure="$(systemd-analyze security --offline=true "$path" 2>/dev/null |
    sed -n 's/.*Overall exposure level for [^:]*: \([0-9.]*\).*/\1/p')"
  [[ -n "$exposure" ]] || fail "no exposure level for $unit"
  echo "$unit: verify clean, exposure $exposure"
  awk -v e="$exposure" -v m="$max_exposure" 'BEGIN { exit !(e <= m) }' ||
    fail "$unit: exposure $exposure > $max_exposure"
done

# ---------------------------------------------------------------- 6. dpkg -r
step "6. dpkg -r (remove): conffiles and calibrations stay"
calibration=/var/lib/startrack/calibrations/cal-package-test.json
runuser -u startrack -- sh -c "echo '{\"stand-in\": \"a calibration\"}' > $calibration"
calibration_sum="$(sha256sum "$calibration")"
dpkg_retry -r startrack
[[ ! -e /usr/sbin/startrackd && ! -e /usr/bin/startrack ]] || fail "programs left after dpkg -r"
[[ -f /etc/startrack/startrackd.yaml ]] || fail "dpkg -r removed the conffile startrackd.yaml"
[[ "$(sha256sum "$calibration")" == "$calibration_sum" ]] || fail "dpkg -r changed $calibration"
[[ -f /var/lib/startrack/patterns.stpdb ]] || fail "dpkg -r removed the pattern database"
echo "after dpkg -r: $(dpkg-query -W -f='${db:Status-Abbrev}' startrack); kept: $calibration," \
  "/var/lib/startrack/{catalog.stcat,patterns.stpdb}, /etc/startrack"

# ---------------------------------------------------------------- 7. dpkg --purge
step "7. dpkg --purge: configuration and rebuildable state go, calibrations stay"
purge_out="$(dpkg_retry --purge startrack 2>&1)"
printf '%s\n' "$purge_out"
[[ ! -e /etc/startrack ]] || fail "/etc/startrack left after purge: $(ls -R /etc/startrack)"
[[ ! -e /var/lib/startrack/catalog.stcat && ! -e /var/lib/startrack/patterns.stpdb ]] ||
  fail "purge left the catalog or the pattern database"
[[ "$(sha256sum "$calibration")" == "$calibration_sum" ]] || fail "purge removed $calibration"
grep -q 'rm -r /var/lib/startrack' <<<"$purge_out" || fail "purge did not say what it kept"
echo "PASS"
