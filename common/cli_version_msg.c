/* hrl_cli_publish_version (common/cli.h): in a file of its own, so that a program or test that does
 * not publish links common/ without the message types. */
#include <string.h>
#include <unistd.h>

#include "common/cli.h"
#include "common/proc.h"
#include "hrl_version_t.h"

static void put_text(int8_t *dst, size_t n, const char *s)
{
    size_t k = strlen(s);
    if (k > n - 1) k = n - 1; /* always NUL-terminated */
    memset(dst, 0, n);
    memcpy(dst, s, k);
}

int hrl_cli_publish_version(lcm_t *lcm, const char *prog)
{
    hrl_version_t v;
    memset(&v, 0, sizeof v);
    v.utime = hrl_wall_us();
    v.pid = (int32_t)getpid();
    put_text(v.program, sizeof v.program, prog);
    put_text(v.version, sizeof v.version, hrl_version);
    put_text(v.commit, sizeof v.commit, hrl_commit);
    return hrl_version_t_publish(lcm, "VERSION", &v) == 0 ? 0 : -1;
}
