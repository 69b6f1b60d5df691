#!/bin/sh
# /init of the VM test's initramfs: loads the CAN modules, makes a vxcan pair, runs the virtual robot
# on vxcan0 and hrl-can + hrl-servo (clocked, playing a posture) on vxcan1 with LCM on loopback,
# records the bus with candump and LCM with lcm-logger, kills hrl-servo to let the watchdog act,
# stops hrl-can with SIGTERM, then writes /out as a tar onto the raw disk /dev/vda and powers off.
export PATH=/usr/sbin:/usr/bin:/sbin:/bin:/hrl/bin
/bin/busybox --install -s
mount -t proc proc /proc
mount -t sysfs sys /sys
mount -t devtmpfs dev /dev
mount -t tmpfs tmp /tmp
ln -sf /proc/self/fd /dev/fd   # bash process substitution (run-robot.sh)
say() { echo "vm: $*"; }
arg() { sed -n "s/.*\\b$1=\\([^ ]*\\).*/\\1/p" /proc/cmdline; }
hold=$(arg hrl_hold); hold=${hold:-2500}

for m in $(cat /modules/order); do insmod "/modules/$m.ko" || say "insmod $m failed"; done
ip-full link set lo up
ip-full route add 224.0.0.0/4 dev lo
ip-full link add vxcan0 type vxcan peer name vxcan1 || say "cannot make a vxcan pair"
ip-full link set vxcan0 up
ip-full link set vxcan1 up
say "kernel $(uname -r); interfaces: $(ls /sys/class/net | tr '\n' ' ')"

cd /hrl
# the supine reading on the stand: the posture and figures were set for its gravity torques
rig="--set vrobot.start_deg=0,0,0 --set sim.fixture=weld_shank --set sim.ground=false --set robot.hip_sign=1"
# TCG emulates the CPU some ten times slower than the host: the whole stack runs a 4 ms period here
# (the sim still steps 1 ms per bus cycle), the watchdog's disable step shortened to fit the test
period=$(arg hrl_period_us); period=${period:-4000}
# and an emulated process may stall for hundreds of ms on a loaded host (0.2-0.5 s seen while the
# other core ran the paper's experiments): the silence that makes a fault is 1 s here, not what the
# test measures (the watchdog's zero/damp/disable steps are)
canset="--set can.period_us=$period --set can.wd_disable_periods=250 --set can.reply_timeout_periods=250 --set can.max_lost_replies=250"
# a reply later than a period is usual here, not lost: each re-send would be one more step of the
# virtual robot (lost_after_periods 25: 100 ms)
canset="$canset --set can.lost_after_periods=25"
canset="$canset --set pitch.timeout_periods=250"
servoset="--set servo.period_us=$period --set servo.max_state_age_us=$((5 * period))"
candump -L any >/out/candump.log 2>/out/candump.err &
cd_pid=$!
hrl-vrobot -c config/vrobot.ini -i vxcan0 $rig --set vrobot.can_timeout_us=$((25 * period)) -v 2>/out/vrobot.err &
vr_pid=$!
lcm-logger -q /out/session.lcm 2>/out/logger.err &
lg_pid=$!
hrl-can -c config/can.ini -i vxcan1 --armed $canset -v >/out/can.out 2>/out/can.err &
can_pid=$!
sleep 1
hrl-servo -c config/servo.ini --mode clocked $servoset >/out/servo.out 2>/out/servo.err &
sv_pid=$!
# the hold is counted in states, i.e. simulated ms (TCG's speed varies with the host's load), with
# a wall-clock limit
say "stack up; holding the posture for $hold states (at most 60 s)"
timeout 60 can_vmtool posture --hip -20 --knee 10 --until-states "$hold" 2>/out/posture.err
say "killing hrl-servo: the watchdog takes over"
kill -9 $sv_pid   # no goodbye: the driver must notice the silence itself
sleep $(( (5 + 50 + 250) * period / 1000000 + 1 ))
# `ip link set ... down/up` sends no RESTARTED error frame: hrl-can must see the interface go down
# (ENETDOWN) and come up again, then wait in FAULT for CLEAR (issue 18)
say "ip link set vxcan1 down, then up"
ip-full link set vxcan1 down
sleep 1
ip-full link set vxcan1 up
sleep 1
say "SIGTERM to hrl-can"
kill $can_pid
wait $can_pid
echo "$?" >/out/can.rc
sleep 0.3
kill $lg_pid $vr_pid $cd_pid
wait
for f in can.err can.out vrobot.err servo.out servo.err; do sed "s/^/vm: $f: /" /out/$f; done
# the bus as the robot's side sees it: with CAN_RAW_LOOPBACK on, candump also shows hrl-can's
# frames on its own vxcan1 (the host checks those), which would count them twice here
grep ' vxcan0 ' /out/candump.log >/out/candump-vxcan0.log
can_vmtool check --lcm-log /out/session.lcm --candump /out/candump-vxcan0.log --hip -20 --knee 10 --tol 5 \
  --watchdog --min-states 500 >/out/check.out 2>&1
echo "$?" >/out/check.rc
sed 's/^/vm: /' /out/check.out

# Part 2: one trial through the whole robot stack, as docs/operating.md 2.6 runs it: hrl-vrobot (the
# robot lying on the ground) on vxcan0, scripts/run-robot.sh (lcm-logger, hrl-can on vxcan1, the
# clocked hrl-servo, hrl-learner and hrl-planner resumed from /hrl/ckpt, waiting for the operator),
# then `place` and `hrl-ctl start`; the run ends after its one trial. The CAN interface check is
# skipped (a vxcan has no bitrate or error state); timeouts widened for TCG as above.
if [ -r /hrl/ckpt/learner.ckpt ]; then
  say "part 2: one trial through run-robot.sh"
  candump -L any >/out/candump-trial.log 2>/dev/null &
  cd2_pid=$!
  hrl-vrobot -c config/vrobot.ini -i vxcan0 --set vrobot.can_timeout_us=$((25 * period)) \
    --control /tmp/vctl -v 2>/out/vrobot-trial.err &
  vr2_pid=$!
  sleep 1
  HRL_ROBOT_SKIP_CAN_CHECK=1 BIN=/hrl/bin bash scripts/run-robot.sh -i vxcan1 --resume /hrl/ckpt \
    -o /out/robot --set run.max_trials=1 --set trial.state_timeout_s=3 $canset $servoset \
    >/out/run-robot.out 2>/out/run-robot.err &
  rr_pid=$!
  up=0
  for i in $(seq 40); do
    line=$(hrl-ctl --lcm 'udpm://239.255.76.67:7667?ttl=1' status 2>/dev/null | grep -i '^can ')
    case "$line" in
      *RUNNING*) up=1; break ;;
      *ESTOP*) hrl-ctl --lcm 'udpm://239.255.76.67:7667?ttl=1' clear >/dev/null 2>&1 ;; # hrl-can starts disarmed
    esac
  done
  say "part 2: hrl-can running: $up"
  echo place >/tmp/vctl
  sleep 2
  hrl-ctl --lcm 'udpm://239.255.76.67:7667?ttl=1' start >/out/ctl-start.out 2>&1
  # the trial's end (a line in trials.csv), at most 90 s; the run then ends by itself (its one
  # counted trial), or the operator ends it (an aborted trial does not count)
  for i in $(seq 90); do [ "$(wc -l </out/robot/trials.csv 2>/dev/null)" -ge 2 ] && break; sleep 1; done
  for i in $(seq 10); do kill -0 $rr_pid 2>/dev/null || break; sleep 1; done
  kill -0 $rr_pid 2>/dev/null && hrl-ctl --lcm 'udpm://239.255.76.67:7667?ttl=1' quit >/dev/null 2>&1
  for i in $(seq 10); do kill -0 $rr_pid 2>/dev/null || break; sleep 1; done
  kill -INT $rr_pid 2>/dev/null
  wait $rr_pid
  echo "$?" >/out/run-robot.rc
  for f in can learner planner servo; do tail -n 3 /out/robot/$f.log 2>/dev/null | sed "s/^/vm: $f.log: /"; done
  kill $vr2_pid $cd2_pid
  wait
  sed 's/^/vm: run-robot: /' /out/run-robot.err | tail -n 6
  sed 's/^/vm: trials.csv: /' /out/robot/trials.csv 2>/dev/null
fi
(cd /out && tar cf /dev/vda .) && sync
say "done"
poweroff -f
