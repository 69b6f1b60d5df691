/* hrl-view: a window that listens to the stack's channels and draws the robot, its sub-goal, the
 * upper level's posture grid and the run's state, live. It only listens: nothing here publishes
 * (tests/integration/view_screenshot.sh checks the source for it). GTK 3 for the window, cairo for
 * the drawing (tools/view/view.c, shared with the headless --screenshot mode, which needs no
 * display). */
#include <errno.h>
#include <getopt.h>
#include <gtk/gtk.h>
#include <glib-unix.h>
#include <lcm/lcm.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "common/cli.h"
#include "common/config.h"
#include "common/proc.h"
#include "common/robot.h"
#include "learn/qlambda.h"
#include "tools/view/view.h"

static const char *prog = "hrl-view";

static void usage(FILE *out)
{
    fprintf(out,
            "Usage: hrl-view [options]\n"
            "A window that listens to the stack and draws, live: the robot as a stick figure\n"
            "(ROBOT_STATE), the current sub-goal's posture as a blue ghost (SUBGOAL), the upper\n"
            "level's posture grid with the cells visited in this trial and the moves of the cell\n"
            "the sub-goal was chosen from (SUBGOAL, TRIAL), and a status line: trial, elapsed\n"
            "time, the last trials' results, successes, servo and CAN state, e-stop and faults in\n"
            "red (TRIAL, LOWER_EVENT, SERVO_STATUS, CAN_STATUS). It never publishes. No message\n"
            "carries Q-values, so the grid shows the moves, not their values.\n"
            "Works on the running stack (make run VIEW=1 opens it beside the run), on\n"
            "lcm-logplayer replays, and on the robot's network (--lcm URL). Keys: q or Esc close.\n"
            "Options:\n"
            "      --lcm URL          LCM URL (default: [lcm] url, $LCM_DEFAULT_URL, else\n"
            "                         " HRL_LCM_DEFAULT_URL ")\n"
            "      --size WxH         window or picture size in pixels (default 960x600)\n"
            "      --stale S          a status channel silent this long is shown in red (default 2)\n"
            "      --screenshot FILE  no window: listen until --after messages were used (or\n"
            "                         --timeout), draw once into FILE (PNG) and exit; prints the\n"
            "                         scene's pixel mapping (ankle x, ground y, px per m)\n"
            "      --after N          messages on the channels above before the screenshot\n"
            "                         (default 1)\n"
            "      --timeout S        longest wait for them (default 10); short of N: the picture\n"
            "                         is still written and the exit status is 3\n"
            "The robot's geometry comes from [robot] and the grid from [upper] of the config, as\n"
            "for the stack (give the same -c FILE as the run, e.g. its stack.ini).\n" HRL_CFG_USAGE HRL_CLI_USAGE
            "  -h, --help             this text\n"
            "Exit status: 0 closed (window, q, Ctrl-C, SIGTERM) or screenshot written; 1 bad input,\n"
            "no display, LCM unavailable or the PNG not written; " HRL_CLI_EXIT_USAGE ";\n"
            "3 screenshot short of messages.\n");
}

typedef struct {
    hrl_view_t view;
    lcm_t *lcm;
    GtkWidget *area;
    int dirty;
    int64_t drawn_us;
} app_t;

static void on_msg(const lcm_recv_buf_t *rb, const char *channel, void *u)
{
    app_t *a = u;
    if (hrl_view_on_message(&a->view, channel, rb->data, (int)rb->data_size, hrl_now_us()) != 0)
        a->dirty = 1;
}

/* ---- the window ---------------------------------------------------------------------------------- */

static gboolean on_draw(GtkWidget *w, cairo_t *cr, gpointer u)
{
    app_t *a = u;
    hrl_view_draw(&a->view, cr, gtk_widget_get_allocated_width(w), gtk_widget_get_allocated_height(w),
                  hrl_now_us());
    a->dirty = 0;
    a->drawn_us = hrl_now_us();
    return TRUE;
}

static gboolean on_lcm(gint fd, GIOCondition cond, gpointer u)
{
    (void)fd;
    app_t *a = u;
    if (cond & (G_IO_ERR | G_IO_HUP | G_IO_NVAL)) {
        hrl_warn(prog, "the LCM socket failed");
        gtk_main_quit();
        return G_SOURCE_REMOVE;
    }
    /* what has come, in one go (at most a few hundred: the window must redraw too) */
    for (int k = 0; k < 500; k++)
        if (hrl_lcm_wait(a->lcm, 0) <= 0) break;
    return G_SOURCE_CONTINUE;
}

static gboolean on_tick(gpointer u)
{
    app_t *a = u;
    /* new messages: at most 25 frames a second; otherwise twice a second (stale marks age) */
    if (a->dirty || hrl_now_us() - a->drawn_us > 500000) gtk_widget_queue_draw(a->area);
    return G_SOURCE_CONTINUE;
}

static gboolean on_signal(gpointer u)
{
    (void)u;
    gtk_main_quit();
    return G_SOURCE_CONTINUE;
}

static gboolean on_key(GtkWidget *w, GdkEventKey *e, gpointer u)
{
    (void)w, (void)u;
    if (e->keyval == GDK_KEY_q || e->keyval == GDK_KEY_Escape) {
        gtk_main_quit();
        return TRUE;
    }
    return FALSE;
}

static int run_window(app_t *a, const char *url, int w, int h)
{
    const char *x = getenv("DISPLAY"), *wl = getenv("WAYLAND_DISPLAY");
    if ((!x || !*x) && (!wl || !*wl))
        hrl_die(prog, "no display (DISPLAY and WAYLAND_DISPLAY unset): hrl-view is a window; use "
                      "ssh -X, Xvfb, or --screenshot FILE for a picture without one");
    if (!gtk_init_check(NULL, NULL))
        hrl_die(prog, "cannot open the display %s (is the X or Wayland server running, and may "
                      "this user use it?)", x && *x ? x : wl);
    GtkWidget *win = gtk_window_new(GTK_WINDOW_TOPLEVEL);
    char title[600];
    snprintf(title, sizeof title, "hrl-view  %s", url);
    gtk_window_set_title(GTK_WINDOW(win), title);
    gtk_window_set_default_size(GTK_WINDOW(win), w, h);
    a->area = gtk_drawing_area_new();
    gtk_container_add(GTK_CONTAINER(win), a->area);
    g_signal_connect(a->area, "draw", G_CALLBACK(on_draw), a);
    g_signal_connect(win, "destroy", G_CALLBACK(gtk_main_quit), NULL);
    g_signal_connect(win, "key-press-event", G_CALLBACK(on_key), NULL);
    /* below the redraw's priority: a busy stack's 1 kHz states must not starve the drawing */
    g_unix_fd_add_full(G_PRIORITY_LOW, lcm_get_fileno(a->lcm),
                       G_IO_IN | G_IO_ERR | G_IO_HUP | G_IO_NVAL, on_lcm, a, NULL);
    g_timeout_add(40, on_tick, a);
    g_unix_signal_add(SIGINT, on_signal, NULL);
    g_unix_signal_add(SIGTERM, on_signal, NULL);
    gtk_widget_show_all(win);
    fprintf(stderr, "%s: listening on %s\n", prog, url);
    gtk_main();
    return 0;
}

/* ---- headless -------------------------------------------------------------------------------------- */

static int run_screenshot(app_t *a, const char *url, const char *file, int w, int h, long after,
                          double timeout_s)
{
    hrl_proc_signals();
    fprintf(stderr, "%s: listening on %s\n", prog, url);
    const int64_t deadline = hrl_now_us() + (int64_t)(timeout_s * 1e6);
    while (hrl_running && a->view.messages < after && hrl_now_us() < deadline)
        if (hrl_lcm_wait(a->lcm, 50) < 0 && errno != EINTR) hrl_die(prog, "LCM: %s", strerror(errno));
    if (!hrl_running) return 0; /* interrupted: no picture */
    cairo_surface_t *s = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
    cairo_t *cr = cairo_create(s);
    hrl_view_draw(&a->view, cr, w, h, hrl_now_us());
    cairo_destroy(cr);
    cairo_status_t st = cairo_surface_write_to_png(s, file);
    cairo_surface_destroy(s);
    if (st != CAIRO_STATUS_SUCCESS)
        hrl_die(prog, "cannot write %s: %s", file, cairo_status_to_string(st));
    hrl_view_layout_t l;
    hrl_view_layout(&a->view, w, h, &l);
    printf("%s: wrote %s (%dx%d) after %ld messages (%ld undecodable); scene: ankle_x %.1f "
           "ground_y %.1f scale %.1f px/m\n",
           prog, file, w, h, a->view.messages, a->view.bad, l.ankle_x, l.ground_y, l.scale);
    if (a->view.messages < after) {
        fprintf(stderr, "%s: heard only %ld of the %ld messages in %.1f s\n", prog,
                a->view.messages, after, timeout_s);
        return 3;
    }
    return 0;
}

static double parse_double(const char *s, const char *what, double min, double max)
{
    return hrl_cli_number(prog, what, s, min, max);
}

enum { OPT_LCM = 2000, OPT_SIZE, OPT_STALE, OPT_SHOT, OPT_AFTER, OPT_TIMEOUT };

int main(int argc, char **argv)
{
    static const struct option longopts[] = {{"lcm", required_argument, NULL, OPT_LCM},
                                             {"size", required_argument, NULL, OPT_SIZE},
                                             {"stale", required_argument, NULL, OPT_STALE},
                                             {"screenshot", required_argument, NULL, OPT_SHOT},
                                             {"after", required_argument, NULL, OPT_AFTER},
                                             {"timeout", required_argument, NULL, OPT_TIMEOUT},
                                             {"help", no_argument, NULL, 'h'},
                                             HRL_CFG_LONG_OPTIONS,
                                             HRL_CLI_LONG_OPTIONS,
                                             {NULL, 0, NULL, 0}};
    hrl_cfg_t *cfg = hrl_cfg_new();
    if (!cfg) hrl_die(prog, "out of memory");
    const char *lcm_cli = NULL, *shot = NULL;
    int w = 960, h = 600, have_after = 0, have_timeout = 0, print_config = 0;
    long after = 1;
    double stale = 2.0, timeout_s = 10;
    int opt;
    while ((opt = hrl_cli_getopt(prog, argc, argv, "c:h", longopts)) != -1) {
        int r = hrl_cfg_option(cfg, opt, optarg);
        if (r < 0) hrl_die(prog, "%s", hrl_cfg_error(cfg));
        if (r > 0) continue;
        switch (opt) {
        case OPT_LCM: lcm_cli = optarg; break;
        case OPT_SIZE: {
            char x;
            if (sscanf(optarg, "%d%c%d", &w, &x, &h) != 3 || x != 'x' || w < 320 || h < 240 ||
                w > 8192 || h > 8192)
                hrl_cli_usage_error(prog, "--size '%.40s': expected WxH with W in 320..8192, H in 240..8192",
                                    optarg);
            break;
        }
        case OPT_STALE: stale = parse_double(optarg, "--stale", 0.01, 3600); break;
        case OPT_SHOT: shot = optarg; break;
        case OPT_AFTER: after = hrl_cli_integer(prog, "--after", optarg, 0, 1000000000), have_after = 1; break;
        case OPT_TIMEOUT:
            timeout_s = parse_double(optarg, "--timeout", 0, 86400), have_timeout = 1;
            break;
        case 'h': usage(stdout); return 0;
        case HRL_CLI_OPT_PRINT_CONFIG: print_config = 1; break;
        default: hrl_cli_usage_error(prog, "option '%s' is not handled", argv[optind - 1]);
        }
    }
    if (optind < argc) hrl_cli_usage_error(prog, "unexpected argument '%s'", argv[optind]);
    if (!shot && (have_after || have_timeout))
        hrl_cli_usage_error(prog, "--after and --timeout go with --screenshot FILE");

    hrl_robot_t robot;
    hrl_robot_default(&robot);
    hrl_ql_params_t qp;
    hrl_ql_params_default(&qp);
    if (hrl_robot_from_config(&robot, cfg) || hrl_ql_params_from_config(&qp, cfg))
        hrl_die(prog, "%s", hrl_cfg_error(cfg));
    const char *url = hrl_cli_lcm_url(prog, cfg, lcm_cli);
    static const char *const owned[] = {NULL}; /* a run's whole config is welcome: read what we need */
    if (hrl_cfg_finish(cfg, owned)) hrl_die(prog, "%s", hrl_cfg_error(cfg));
    if (print_config) return hrl_cfg_print(cfg, stdout) == 0 && fflush(stdout) == 0 ? 0 : 1;
    hrl_ql_t *ql = hrl_ql_new(&qp, 1);
    if (!ql) hrl_die(prog, "the [upper] grid is not valid (each range a whole number of steps)");

    app_t *a = calloc(1, sizeof *a);
    if (!a) hrl_die(prog, "out of memory");
    hrl_view_init(&a->view, &robot, ql);
    a->view.stale_s = stale;
    a->lcm = lcm_create(url);
    if (!a->lcm) hrl_die(prog, "cannot open LCM at %s", url);
    /* parentheses: LCM anchors the expression as ^...$ */
    lcm_subscribe(a->lcm, "(" HRL_VIEW_CHANNELS ")", on_msg, a);

    int rc = shot ? run_screenshot(a, url, shot, w, h, after, timeout_s) : run_window(a, url, w, h);
    lcm_destroy(a->lcm);
    free(a);
    hrl_ql_free(ql);
    hrl_cfg_free(cfg);
    return rc;
}
