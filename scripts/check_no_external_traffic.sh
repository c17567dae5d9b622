#!/usr/bin/env bash
# Run a command while tcpdump watches every non-loopback interface; report the
# packets seen there and fail if any DDS/RTPS traffic left the loopback.
#
# Usage: scripts/check_no_external_traffic.sh [-i IFACE[,IFACE...]] [--] COMMAND [ARGS...]
#   e.g. scripts/check_no_external_traffic.sh -- .venv/bin/python -m pytest -q test/nodes/test_replay_node.py
#
# Counts reported per interface (capture = everything seen while COMMAND ran):
#   all      every packet (includes unrelated machine traffic)
#   udp      every UDP packet (IPv4 + IPv6)
#   dds      UDP to/from ports 7400-32900 (RTPS ports of ROS domains 0..101; 7400-7700 = domain 0/1)
#   rtps     UDP packets whose payload starts with the RTPS magic "RTPS" (any port)
# PASS requires dds == 0 and rtps == 0 on every interface.
# Exit status: 0 pass (and COMMAND succeeded), 3 DDS traffic seen, otherwise COMMAND's status.
# Needs root (or CAP_NET_RAW) and tcpdump (apt-get update && apt-get install -y tcpdump).
set -u

ifaces=""
if [[ "${1:-}" == "-i" ]]; then
    ifaces="${2//,/ }"
    shift 2
fi
[[ "${1:-}" == "--" ]] && shift
if [[ $# -eq 0 ]]; then
    sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'
    exit 2
fi
if ! command -v tcpdump >/dev/null 2>&1; then
    echo "check_no_external_traffic: tcpdump not found (apt-get update && apt-get install -y tcpdump)" >&2
    exit 2
fi
if [[ -z "$ifaces" ]]; then
    for dev in /sys/class/net/*; do
        name=$(basename "$dev")
        [[ "$name" == "lo" ]] && continue
        [[ "$(cat "$dev/operstate" 2>/dev/null)" == "down" ]] && continue
        ifaces="$ifaces $name"
    done
fi
ifaces=$(echo $ifaces)
if [[ -z "$ifaces" ]]; then
    echo "check_no_external_traffic: no non-loopback interface is up; nothing to watch" >&2
fi

workdir=$(mktemp -d /tmp/check_no_external_traffic.XXXXXX)
declare -A dump_pid
cleanup() {
    for iface in "${!dump_pid[@]}"; do
        kill -INT "${dump_pid[$iface]}" 2>/dev/null
    done
}
trap cleanup EXIT

for iface in $ifaces; do
    tcpdump -i "$iface" -n -U -s 128 -w "$workdir/$iface.pcap" 2>"$workdir/$iface.log" &
    dump_pid[$iface]=$!
done
# wait until each capture is really listening
for iface in $ifaces; do
    for _ in $(seq 1 100); do
        grep -q "listening on" "$workdir/$iface.log" 2>/dev/null && break
        if ! kill -0 "${dump_pid[$iface]}" 2>/dev/null; then
            echo "check_no_external_traffic: tcpdump on $iface failed:" >&2
            cat "$workdir/$iface.log" >&2
            exit 2
        fi
        sleep 0.05
    done
done

echo "check_no_external_traffic: watching [$ifaces] while running: $*" >&2
start=$(date +%s.%N)
"$@"
rc=$?
end=$(date +%s.%N)
sleep 1  # late packets (e.g. a participant's last announcement)
for iface in $ifaces; do
    kill -INT "${dump_pid[$iface]}" 2>/dev/null
    wait "${dump_pid[$iface]}" 2>/dev/null
    unset "dump_pid[$iface]"
done

count() {  # count FILE FILTER
    tcpdump -n -r "$1" "$2" 2>/dev/null | wc -l
}
rtps_filter='(ip and udp and udp[8:4] = 0x52545053) or (ip6 and udp and ip6[48:4] = 0x52545053)'
fail=0
printf 'check_no_external_traffic: command exit %s, %.1f s\n' "$rc" "$(echo "$end - $start" | bc)"
for iface in $ifaces; do
    file="$workdir/$iface.pcap"
    all=$(count "$file" '')
    udp=$(count "$file" 'udp')
    dds=$(count "$file" 'udp portrange 7400-32900')
    rtps=$(count "$file" "$rtps_filter")
    verdict=PASS
    if [[ "$dds" -ne 0 || "$rtps" -ne 0 ]]; then verdict=FAIL; fail=1; fi
    echo "check_no_external_traffic: $iface: all=$all udp=$udp dds=$dds rtps=$rtps -> $verdict"
    if [[ "$udp" -ne 0 ]]; then
        tcpdump -n -r "$file" udp 2>/dev/null | head -5 | sed 's/^/    /'
    fi
done
rm -rf "$workdir"
if [[ $fail -ne 0 ]]; then
    echo "check_no_external_traffic: FAIL: DDS traffic left the loopback" >&2
    exit 3
fi
echo "check_no_external_traffic: PASS: no DDS traffic on [$ifaces]"
exit "$rc"
