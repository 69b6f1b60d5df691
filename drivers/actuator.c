/* The actuator types hrl-can knows: a new protocol adds its table here. */
#include "drivers/actuator.h"

#include <string.h>

static const hrl_actuator_ops_t *const TYPES[HRL_ACT_TYPES] = {[HRL_ACT_MIT] = &hrl_actuator_mit};

const hrl_actuator_ops_t *hrl_actuator_ops(int type)
{
    return type >= 0 && type < HRL_ACT_TYPES ? TYPES[type] : NULL;
}

int hrl_actuator_type(const char *name)
{
    for (int t = 0; t < HRL_ACT_TYPES; t++)
        if (name && !strcmp(name, TYPES[t]->name)) return t;
    return -1;
}

const char *const *hrl_actuator_names(void)
{
    static const char *names[HRL_ACT_TYPES + 1];
    for (int t = 0; t < HRL_ACT_TYPES; t++) names[t] = TYPES[t]->name;
    names[HRL_ACT_TYPES] = NULL;
    return names;
}
