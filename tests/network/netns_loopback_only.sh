#!/usr/bin/env bash
# Proves the transport default on the wire: `alma launch` runs inside a network namespace that has a veth link
# (up, with an address and a default route, so that any DDS traffic off loopback would leave through it) and
# the veth's transmit counter must not move. A positive control then opts into that interface through the
# launch file (transport.interfaces/peers) and must see packets, which shows the counter measures something.
# Both namespaces are created here and removed on exit; nothing touches the host's own network.
#   usage: netns_loopback_only.sh <alma executable> <launch file> [seconds]
# Exit code 77 (skip) when not root or when network namespaces are not permitted.
set -uo pipefail
alma="$1"
launch="$2"
seconds="${3:-6}"
tag="$$"
ns_a="alma_test_a_${tag}"
ns_b="alma_test_b_${tag}"
veth_a="alma_a${tag}"
veth_b="alma_b${tag}"
veth_a="${veth_a:0:15}"
veth_b="${veth_b:0:15}"
work="$(mktemp -d)"

skip() { echo "SKIP: $*"; exit 77; }
cleanup() {
  ip netns del "$ns_a" 2>/dev/null
  ip netns del "$ns_b" 2>/dev/null
  rm -rf "$work"
}
trap cleanup EXIT

[ "$(id -u)" -eq 0 ] || skip "needs root to create network namespaces"
command -v ip >/dev/null || skip "iproute2 (ip) is not installed"
ip netns add "$ns_a" 2>/dev/null || skip "ip netns add is not permitted here"
ip netns add "$ns_b" || skip "ip netns add is not permitted here"
ip link add "$veth_a" type veth peer name "$veth_b" 2>/dev/null || skip "veth links are not permitted here"
ip link set "$veth_a" netns "$ns_a"
ip link set "$veth_b" netns "$ns_b"
for ns in "$ns_a" "$ns_b"; do
  # No IPv6: the kernel would send router solicitations and MLD reports on its own.
  ip netns exec "$ns" sysctl -qw net.ipv6.conf.all.disable_ipv6=1 net.ipv6.conf.default.disable_ipv6=1
  ip netns exec "$ns" ip link set lo up
done
ip netns exec "$ns_a" ip addr add 10.231.7.1/24 dev "$veth_a"
ip netns exec "$ns_b" ip addr add 10.231.7.2/24 dev "$veth_b"
ip netns exec "$ns_a" ip link set "$veth_a" up
ip netns exec "$ns_b" ip link set "$veth_b" up
ip netns exec "$ns_a" ip route add default via 10.231.7.2
sleep 1

tx_packets() { ip netns exec "$ns_a" cat "/sys/class/net/$veth_a/statistics/tx_packets"; }

run_launch() {  # $1: launch file, $2: log
  ip netns exec "$ns_a" env ALMA_DOMAIN_ID=7 "$alma" launch "$1" --duration "$seconds" >"$2" 2>&1
}

before="$(tx_packets)"
run_launch "$launch" "$work/default.log"
rc=$?
after="$(tx_packets)"
cat "$work/default.log"
if [ "$rc" -ne 0 ]; then
  echo "FAIL: alma launch exited with $rc inside the namespace"
  exit 1
fi
sent=$((after - before))
echo "default transport: $sent packets sent on $veth_a during ${seconds}s of alma launch"

# Positive control: the same components, opted into the veth for multi-host use.
control="$work/multihost.yaml"
# Relative params_file paths resolve next to the launch file: bring its parameter files along.
[ -d "$(dirname "$launch")/params" ] && cp -r "$(dirname "$launch")/params" "$work/"
{
  echo "transport: {interfaces: [10.231.7.1], peers: [10.231.7.2]}"
  sed -n '/^processes:/,$p;/^components:/,$p' "$launch"
} >"$control"
before_c="$(tx_packets)"
run_launch "$control" "$work/control.log"
rc_c=$?
after_c="$(tx_packets)"
sent_c=$((after_c - before_c))
echo "multi-host opt-in (control): $sent_c packets sent on $veth_a"

status=0
if [ "$sent" -ne 0 ]; then
  echo "FAIL: the default transport sent $sent packets on a non-loopback interface"
  status=1
fi
if [ "$rc_c" -ne 0 ] || [ "$sent_c" -eq 0 ]; then
  cat "$work/control.log"
  echo "FAIL: control run (rc $rc_c) sent no packets on $veth_a: the measurement cannot see traffic"
  status=1
fi
[ "$status" -eq 0 ] && echo "PASS: no packet on the veth with the default transport"
exit "$status"
