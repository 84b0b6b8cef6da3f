/* felds CLI — `felds report`: a campaign's recordings analysed, drop by drop, into one page. */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "json.h"
#include "progress.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds report FILE [--drops NAME,...] [--free NAME,...] [--set key=value ...]\n"
    "                    [--out DIR] [--json] [--quiet]\n\n"
    "Analyses the recordings of every drop of the campaign FILE that names them\n"
    "(drops.NAME.recordings: a folder as felds synth drop writes it, docs/sensors.md, or a\n"
    "recordings file naming each camera's clip, calibration and clock_offset and the load\n"
    "cells' file; felds synth campaign writes such a FILE) and writes one report\n"
    "(docs/report.md). A camera left out says why (no clip, no calibration, no flash and no\n"
    "clock_offset, the probe in fewer than 2 frames).\n"
    "  load cells   loadcells.txt: the release, the impact, eq. 5.4's impact speed\n"
    "  cameras      cameras/NAME/ (video.mkv, video.mp4 or frames/): calibrated from\n"
    "               calibration.csv (else camera.yaml), put on the load cells' clock by the\n"
    "               LED flash (flash.time), the probe tracked in every frame\n"
    "  path         triangulated from every camera on the clock; where it bends\n"
    "  fit          the flight fitted to the path from the release (felds fit): --free, by\n"
    "               default scale,friction,speed (a jammed drop: friction,speed,jam_start);\n"
    "               each camera's clock moved by its flash's uncertainty and the path\n"
    "               fitted again: the changes join the standard errors (clock_stderr)\n"
    "  outcome      docked: an impact on the cells and the probe held at the face;\n"
    "               without load cells a path that ends off the face is unknown (null)\n"
    "--drops limits it to some drops; --set applies to every drop, over its own values.\n"
    "Writes into DIR (default felds-out): index.html (one page, the figures inlined),\n"
    "results.csv (one row per drop: Table 4.1's parameters, the recorded and the found\n"
    "outcome, the release and impact, the launch speed, force scale and friction with their\n"
    "standard errors, the bend, and the model's flight of the drop beside them),\n"
    "friction.png, scale.png, and per drop NAME/ with path.csv,\n"
    "fit.csv, cells.csv and their figures.\n"
    "JSON: {drops:[{drop, docked, recorded_docked, t_release_s, t_impact_s,\n"
    "impact_speed_cells_m_s, cameras, camera_details:[{camera, used, frames, detected,\n"
    "flash_found, clock_offset_s, clock_sigma_s, clock_given, left_out}], points,\n"
    "parameters:{NAME:{value, stderr, clock_stderr,\n"
    "identifiable}}, rms_residual_m, simulated:{docked, outcome, launch_speed_m_s,\n"
    "impact_speed_m_s}}], agreeing, recorded, report}.\n";

const struct cli_command cli_report_command = {
    "report", run, "a campaign's recordings analysed into one report", help_text};

enum { OPT_DROPS = OPT_FIRST_COMMAND_OPTION, OPT_FREE };

static int listed(const char *list, const char *name)
{
    if (!list)
        return 1;
    size_t n = strlen(name);
    for (const char *p = list; (p = strstr(p, name)) != NULL; p += n)
        if ((p == list || p[-1] == ',') && (p[n] == ',' || p[n] == '\0'))
            return 1;
    return 0;
}

/* Every name of --drops is a drop of the campaign with recordings: a misspelt one would be
 * left out unseen. */
static int drops_known(const struct felds_config *campaign, const char *list)
{
    char buf[1024];
    if (!list)
        return 0;
    snprintf(buf, sizeof buf, "%s", list);
    for (char *save = NULL, *name = strtok_r(buf, ",", &save); name;
         name = strtok_r(NULL, ",", &save)) {
        const struct felds_drop *d = felds_config_find_drop(campaign, name);
        if (!d)
            return cli_usage(&cli_report_command, "--drops: no drop '%s' in the experiment",
                             name);
        if (!d->recordings[0])
            return cli_usage(&cli_report_command,
                             "--drops: %s has no recordings (drops.%s.recordings)", name, name);
    }
    return 0;
}

static void print_json(const struct felds_config *cfg, const struct felds_drop_analysis *a,
                       const int *index, int n, const char *page)
{
    struct json j;
    json_init(&j, stdout);
    json_object_begin(&j, NULL);
    json_array_begin(&j, "drops");
    int agreeing = 0, recorded = 0;
    for (int i = 0; i < n; i++) {
        const struct felds_drop *d = &cfg->drops[index[i]];
        int cams = 0;
        for (int k = 0; k < a[i].ncameras; k++)
            cams += a[i].cameras[k].used;
        json_object_begin(&j, NULL);
        json_string(&j, "drop", d->name);
        if (a[i].docked >= 0)
            json_bool(&j, "docked", a[i].docked);
        else
            json_null(&j, "docked");
        if (d->docked >= 0) {
            json_bool(&j, "recorded_docked", d->docked);
            recorded++, agreeing += d->docked == a[i].docked;
        } else {
            json_null(&j, "recorded_docked");
        }
        json_number(&j, "t_release_s", a[i].t_release);
        json_number(&j, "t_impact_s", a[i].t_impact);
        json_number(&j, "impact_speed_cells_m_s", a[i].impact_speed_cells);
        json_int(&j, "cameras", cams);
        json_array_begin(&j, "camera_details");
        for (int k = 0; k < a[i].ncameras; k++) {
            const struct felds_drop_camera *c = &a[i].cameras[k];
            json_object_begin(&j, NULL);
            json_string(&j, "camera", c->name);
            json_bool(&j, "used", c->used);
            json_int(&j, "frames", c->frames);
            json_int(&j, "detected", c->detected);
            json_bool(&j, "flash_found", c->flash_found);
            json_number(&j, "clock_offset_s", c->offset);
            json_number(&j, "clock_sigma_s", c->used ? c->flash_sigma : NAN);
            json_bool(&j, "clock_given", c->clock_given);
            json_string(&j, "left_out", c->left_out);
            json_object_end(&j);
        }
        json_array_end(&j);
        json_int(&j, "points", a[i].points);
        json_object_begin(&j, "parameters");
        for (int k = 0; a[i].fitted && k < a[i].fit.count; k++) {
            const struct felds_fit_value *v = &a[i].fit.values[k];
            json_object_begin(&j, v->name);
            json_number(&j, "value", v->value);
            json_number(&j, "stderr", v->error);
            json_number(&j, "clock_stderr", v->clock_error);
            json_bool(&j, "identifiable", v->identifiable);
            json_object_end(&j);
        }
        json_object_end(&j);
        json_number(&j, "rms_residual_m", a[i].fitted ? a[i].fit.rms_residual : NAN);
        const struct felds_flight_result *m = &a[i].simulated.flight;
        json_object_begin(&j, "simulated");
        json_bool(&j, "docked", m->outcome == FELDS_DOCKED);
        json_string(&j, "outcome", felds_outcome_name(m->outcome));
        json_number(&j, "launch_speed_m_s", m->launch_speed);
        json_number(&j, "impact_speed_m_s", m->impact_speed);
        json_object_end(&j);
        json_object_end(&j);
    }
    json_array_end(&j);
    json_int(&j, "agreeing", agreeing);
    json_int(&j, "recorded", recorded);
    json_string(&j, "report", page);
    json_object_end(&j);
}

static void print_text(const struct felds_config *cfg, const struct felds_drop_analysis *a,
                       const int *index, int n, const char *page)
{
    for (int i = 0; i < n; i++) {
        const struct felds_drop *d = &cfg->drops[index[i]];
        printf("%s: %s", d->name,
               a[i].docked < 0 ? "docked unknown (no load cells, the path ends off the face)"
                               : a[i].docked ? "docked" : "not docked");
        if (d->docked >= 0 && d->docked != a[i].docked)
            printf(" (recorded: %s)", d->docked ? "docked" : "not docked");
        printf(", %ld points", a[i].points);
        for (int k = 0; a[i].fitted && k < a[i].fit.count; k++) {
            const struct felds_fit_value *v = &a[i].fit.values[k];
            printf(", %s %.4g ± %.2g", v->name, v->value, v->error);
        }
        printf("\n");
        for (int k = 0; k < a[i].ncameras; k++)
            if (!a[i].cameras[k].used)
                printf("  %s left out: %s\n", a[i].cameras[k].name, a[i].cameras[k].left_out);
    }
    printf("report: %s\n", page);
}

/* Each listed drop with recordings, analysed with its own values. */
static int analyse(const char *file, const char *only, unsigned free_mask,
                   const struct cli_common *co, const struct felds_config *campaign,
                   struct felds_drop_analysis *a, int *index, int *n)
{
    static struct felds_config cfg;
    struct progress bar;
    progress_start(&bar, "report", co->quiet || co->json);
    int code = drops_known(campaign, only);
    *n = 0;
    for (int i = 0; i < campaign->n_drops && code == 0; i++) {
        const struct felds_drop *d = &campaign->drops[i];
        if (!d->recordings[0] || !listed(only, d->name))
            continue;
        if ((code = cli_load_experiment(file, d->name, co, &cfg)) != 0)
            break;
        if ((free_mask & FELDS_FIT_JAM_VALUES) && cfg.tether.jam.active != 1) {
            code = cli_usage(&cli_report_command,
                             "--free: %s's tether does not jam: free the jam's values for the "
                             "jammed drops alone (--drops)",
                             d->name);
            break;
        }
        char dir[FELDS_PATH_MAX];
        struct felds_error err;
        felds_error_clear(&err);
        if (felds_config_path(&cfg, d->recordings, dir, sizeof dir) != FELDS_OK) {
            code = cli_usage(&cli_report_command, "drops.%s.recordings: too long", d->name);
            break;
        }
        const struct felds_drop_analysis_options o = {free_mask, 0};
        if (felds_drop_analyse(&cfg, dir, &o, &a[*n], &err) != FELDS_OK) {
            code = cli_report(&err);
            break;
        }
        snprintf(a[*n].name, sizeof a[*n].name, "%s", d->name);
        index[(*n)++] = i;
        progress_update(&bar, (double)(i + 1) / campaign->n_drops);
    }
    progress_finish(&bar);
    if (code == 0 && *n == 0)
        code = cli_usage(&cli_report_command, "no drop of %s has recordings to analyse "
                         "(drops.NAME.recordings; felds synth campaign writes them)",
                         file ? file : "the built-in experiment");
    return code;
}

static int run(int argc, char **argv)
{
    static const struct option options[] = {{"drops", required_argument, NULL, OPT_DROPS},
                                            {"free", required_argument, NULL, OPT_FREE},
                                            CLI_COMMON_OPTIONS,
                                            {0, 0, 0, 0}};
    struct cli_common co = {0};
    const char *only = NULL;
    unsigned free_mask = 0;
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_report_command, &co, &c)) ==
           CLI_OPTION) {
        if (c == OPT_DROPS)
            only = optarg;
        else if (cli_fit_free(&cli_report_command, optarg, &free_mask))
            return 2;
    }
    if (code != CLI_DONE)
        return code;
    const char *file;
    if (cli_experiment_argument(&cli_report_command, argc, argv, &file))
        return 2;
    static struct felds_config campaign;
    if ((code = cli_load_experiment(file, NULL, &co, &campaign)) != 0)
        return code;
    static struct felds_drop_analysis a[FELDS_MAX_DROPS];
    int index[FELDS_MAX_DROPS], n = 0;
    code = analyse(file, only, free_mask, &co, &campaign, a, index, &n);
    const char *dir = co.out_dir ? co.out_dir : "felds-out";
    char page[FELDS_PATH_MAX] = "";
    struct felds_error err;
    felds_error_clear(&err);
    if (code == 0 && (code = cli_make_out_dir(dir)) == 0 &&
        (felds_report_write(&campaign, a, index, n, NULL, 0, dir, &err) != FELDS_OK ||
         felds_output_join(page, sizeof page, dir, "index.html", &err) != FELDS_OK))
        code = cli_report(&err);
    if (code == 0 && co.json)
        print_json(&campaign, a, index, n, page);
    else if (code == 0 && !co.quiet)
        print_text(&campaign, a, index, n, page);
    for (int i = 0; i < n; i++)
        felds_drop_analysis_free(&a[i]);
    return code;
}
