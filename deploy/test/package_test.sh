#!/usr/bin/env bash
# deploy_packages (ctest label deploy): builds the Debian packages with CPack into a temporary
# directory and checks each with dpkg-deb: the files it must contain, its control fields
# (dependencies, conffiles, maintainer scripts) and that every path the systemd units and the
# default environment name is installed by the packages.
#   package_test.sh BUILD_DIR CPACK BIN1,BIN2,...   (the dozer executables this build has)
set -euo pipefail
build=$1
cpack=$2
IFS=, read -r -a binaries <<<"${3:-}"

tmp=$(mktemp -d /tmp/dozer-package-test.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }

"$cpack" --config "$build/CPackConfig.cmake" -G DEB -B "$tmp/out" >"$tmp/cpack.log" 2>&1 || {
  cat "$tmp/cpack.log" >&2
  echo "FAIL: cpack failed" >&2
  exit 1
}

# Each package read once: contents (dpkg-deb -c), control fields (-I), control members (-e),
# files (-x, all packages into one root as dpkg would install them).
root=$tmp/root
for deb in "$tmp/out"/*.deb; do
  pkg=$(basename "$deb"); pkg=${pkg%%_*}
  dpkg-deb -c "$deb" | awk '{print $6}' | sed 's|^\./|/|; s|/$||' >"$tmp/$pkg.list"
  dpkg-deb -I "$deb" >"$tmp/$pkg.info"
  mkdir -p "$tmp/ctl/$pkg"
  dpkg-deb -e "$deb" "$tmp/ctl/$pkg"
  dpkg-deb -x "$deb" "$root"
done

have_pkg() { [ -f "$tmp/$1.list" ] || { fail "no $1 package in: $(ls "$tmp/out")"; return 1; }; }

has_bin() { local b; for b in "${binaries[@]}"; do [ "$b" = "$1" ] && return 0; done; return 1; }

# check_contents PACKAGE PATH...: each PATH (absolute, as installed) is in the package.
check_contents() {
  local pkg=$1 p
  shift
  have_pkg "$pkg" || return 0
  for p in "$@"; do
    grep -qxF "$p" "$tmp/$pkg.list" || fail "$pkg does not contain $p"
  done
}

# check_field PACKAGE FIELD REGEX: the control field (dpkg-deb -I) matches.
check_field() {
  local value
  have_pkg "$1" || return 0
  value=$(sed -n "s/^ $2: //p" "$tmp/$1.info")
  grep -qE "$3" <<<"$value" || fail "$1: $2 '$value' does not match /$3/"
}

# check_control_file PACKAGE FILE [REGEX]: the control member exists (and contains REGEX).
check_control_file() {
  have_pkg "$1" || return 0
  [ -f "$tmp/ctl/$1/$2" ] || { fail "$1 has no $2"; return 0; }
  if [ -n "${3:-}" ]; then grep -qE "$3" "$tmp/ctl/$1/$2" || fail "$1 $2 lacks /$3/"; fi
  case $2 in postinst | prerm | postrm)
    [ -x "$tmp/ctl/$1/$2" ] || fail "$1 $2 is not executable"
    sh -n "$tmp/ctl/$1/$2" || fail "$1 $2: shell syntax error" ;;
  esac
}

# ---- contents --------------------------------------------------------------------------------
check_contents dozer-common /usr/share/dozer/fastdds/loopback.xml /usr/share/dozer/fastdds/machine.xml \
  /usr/share/dozer/fastdds/machine-secure.xml /usr/sbin/dozer-security-setup /etc/dozer/security \
  /usr/share/doc/dozer-common/security.md \
  /usr/lib/sysusers.d/dozer.conf /etc/default/dozer /usr/share/dozer/can/dozer.dbc \
  /usr/share/doc/dozer-common/operations.md /etc/dozer/machine/dh13k.yaml
mapping=(/etc/dozer/mapping.yaml /lib/systemd/system/dozer-mapping.service)
has_bin dozer-mapping && mapping+=(/usr/bin/dozer-mapping)
check_contents dozer-mapping "${mapping[@]}"
control=(/etc/dozer/control.yaml /lib/systemd/system/dozer-control.service /lib/systemd/system/dozer-can@.service)
has_bin dozer-control && control+=(/usr/bin/dozer-control)
check_contents dozer-control "${control[@]}"
tools=(/etc/dozer/sim.yaml /usr/share/dozer/config/machine/dh13k.yaml /usr/share/dozer/config/scenarios/gentle.yaml
  /usr/share/dozer/config/scenarios/undulating.yaml)
has_bin dozer-spy && tools+=(/usr/bin/dozer-spy)
has_bin dozer-sim && tools+=(/usr/bin/dozer-sim)
has_bin dozer-report && tools+=(/usr/bin/dozer-report)
has_bin dozer-viz && tools+=(/usr/bin/dozer-viz /etc/dozer/viz.yaml /usr/share/dozer/foxglove/dozer-layout.json)
check_contents dozer-tools "${tools[@]}"

# Each file is in exactly one package (dpkg refuses two packages owning one path).
for l in "$tmp"/*.list; do
  while IFS= read -r f; do [ -d "$root$f" ] || echo "$f"; done <"$l"
done | sort | uniq -d >"$tmp/dups"
[ -s "$tmp/dups" ] && fail "files in more than one package: $(tr '\n' ' ' <"$tmp/dups")"
# Nothing from the build or test trees (test binaries, benchmarks) is packaged.
for l in "$tmp"/*.list; do
  grep -E '_test|bench_|itest_|test-bin' "$l" && fail "$(basename "$l" .list) ships test files"
done

# ---- control fields, conffiles, maintainer scripts -----------------------------------------------
check_field dozer-common Architecture '^all$'
# Each package has its own synopsis (the first Description line).
check_field dozer-common Description 'shared files'
check_field dozer-mapping Description 'mapping service'
check_field dozer-control Description 'control service'
check_field dozer-tools Description 'spy'
for p in dozer-mapping dozer-control dozer-tools; do
  check_field $p Depends 'dozer-common \(= [0-9.]+-[0-9]+\)'
done
if command -v dpkg-shlibdeps >/dev/null; then
  # Runtime libraries found by dpkg-shlibdeps from the binaries (Fast DDS, yaml-cpp, systemd).
  has_bin dozer-mapping && check_field dozer-mapping Depends 'libfastrtps[0-9.]+' && check_field dozer-mapping Depends 'libc6'
  has_bin dozer-control && check_field dozer-control Depends 'libfastrtps[0-9.]+' && check_field dozer-control Depends 'libsystemd0'
  has_bin dozer-spy && check_field dozer-tools Depends 'libfastrtps[0-9.]+'
fi
check_control_file dozer-common postinst 'systemd-sysusers /usr/lib/sysusers.d/dozer.conf'
check_control_file dozer-common conffiles '^/etc/default/dozer$'
check_control_file dozer-common conffiles '^/etc/dozer/machine/dh13k.yaml$'
for svc in mapping control; do
  check_control_file dozer-$svc postinst 'systemctl daemon-reload'
  check_control_file dozer-$svc prerm "systemctl stop dozer-$svc.service"
  check_control_file dozer-$svc postrm 'systemctl daemon-reload'
  check_control_file dozer-$svc conffiles "^/etc/dozer/$svc.yaml$"
  # Installing must not start or enable the service.
  grep -qE 'systemctl (start|enable|restart)' "$tmp/ctl/dozer-$svc/postinst" && fail "dozer-$svc postinst starts the service"
done
check_control_file dozer-tools conffiles '^/etc/dozer/sim.yaml$'

# ---- paths the units and /etc/default/dozer reference are installed --------------------------
installed() { [ -e "$root$1" ] || [ -L "$root$1" ]; }
for unit in "$root"/lib/systemd/system/*.service; do
  name=$(basename "$unit")
  while IFS= read -r line; do
    case $line in
      ExecStart=* | ExecStartPre=* | ExecStop=*)
        cmd=${line#*=}; cmd=${cmd#-}; exe=${cmd%% *}
        case $exe in
          /usr/bin/dozer-*)
            if has_bin "$(basename "$exe")"; then installed "$exe" || fail "$name: $exe is not in the packages"; fi ;;
          /*) [ -x "$exe" ] || fail "$name: $exe does not exist on this system" ;;
          *) fail "$name: relative executable $exe" ;;
        esac
        # --config FILE
        if [[ $cmd =~ --config[[:space:]]+([^[:space:]]+) ]]; then
          installed "${BASH_REMATCH[1]}" || fail "$name: config ${BASH_REMATCH[1]} is not in the packages"
        fi ;;
      EnvironmentFile=*)
        f=${line#*=}; f=${f#-}
        installed "$f" || fail "$name: EnvironmentFile $f is not in the packages" ;;
      Documentation=file://*)
        f=${line#Documentation=file://}
        installed "$f" || fail "$name: Documentation $f is not in the packages" ;;
    esac
  done <"$unit"
  grep -q '^User=dozer$' "$unit" && { grep -q '^u[[:space:]]\+dozer' "$root/usr/lib/sysusers.d/dozer.conf" || fail "$name: User=dozer but sysusers does not create it"; }
  grep -q '^WantedBy=multi-user.target$' "$unit" || fail "$name: no [Install] WantedBy=multi-user.target"
done
profile=$(sed -n 's/^DOZER_FASTDDS_PROFILE=//p' "$root/etc/default/dozer")
[ -n "$profile" ] && { installed "$profile" || fail "/etc/default/dozer: DOZER_FASTDDS_PROFILE=$profile is not in the packages"; }

# ---- the installed binaries run and read the installed config -------------------------------
# From / (no config/ folder): --print-config parses /etc/dozer/*.yaml as shipped.
for svc in mapping control; do
  has_bin dozer-$svc || continue
  (cd / && "$root/usr/bin/dozer-$svc" --config "$root/etc/dozer/$svc.yaml" --print-config >"$tmp/$svc.out" 2>&1) \
    || fail "installed dozer-$svc --print-config: $(head -3 "$tmp/$svc.out")"
  grep -q '^dds:' "$tmp/$svc.out" || fail "installed dozer-$svc printed no config"
done
if has_bin dozer-spy; then
  (cd / && "$root/usr/bin/dozer-spy" --help >/dev/null 2>&1) || fail "installed dozer-spy --help failed"
fi

ls -l "$tmp/out"/*.deb | awk '{print $5, $9}' | sed "s|$tmp/out/||"
if [ "$failures" -ne 0 ]; then
  echo "$failures check(s) failed" >&2
  exit 1
fi
echo "deploy_packages: all checks passed"
