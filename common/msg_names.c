/* The operator's names of the message constants (common/msg_names.h). */
#include "common/msg_names.h"

#include <stddef.h>

#define NAME(table, i) ((i) >= 0 && (i) < (int)(sizeof table / sizeof table[0]) && table[i] ? table[i] : "?")

const char *hrl_name_phase(int p)
{
    static const char *const n[] = {"--", "running", "ended", "idle", "done"};
    return NAME(n, p);
}

const char *hrl_name_result(int r)
{
    static const char *const n[] = {"none", "success", "fall", "timeout", "abort"};
    return NAME(n, r);
}

const char *hrl_name_event(int k)
{
    static const char *const n[] = {NULL, "reached", "fall", "timeout", "stood", "abort", "not-ready"};
    return NAME(n, k);
}

const char *hrl_name_safety(int s)
{
    static const char *const n[] = {"OK", "NO_STATE", "STALE_STATE", "NONFINITE", "JOINT_LIMIT",
                                    "ESTOP", "STOPPED"};
    return NAME(n, s);
}

const char *hrl_name_can_state(int s)
{
    static const char *const n[] = {"INIT", "WAIT_DEVICES", "RUNNING", "SAFE", "FAULT", "ESTOP",
                                    "BUS_OFF"};
    return NAME(n, s);
}

const char *hrl_name_watchdog(int w)
{
    static const char *const n[] = {"OK", "ZERO", "DAMP", "DISABLED"};
    return NAME(n, w);
}

const char *hrl_name_can_fault(int c)
{
    static const char *const n[] = {"none", "silent", "motor-error", "over-temp", "pitch",
                                    "bus-off", "motor-reset", "start-pose", "link-down"};
    return NAME(n, c);
}

const char *hrl_name_reply_id(int r)
{
    static const char *const n[] = {"unknown", "master", "motor"};
    return NAME(n, r);
}
