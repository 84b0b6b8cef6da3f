/* felds CLI — `felds synth drop`: a simulated drop's recordings, as the real ones were made. */
#include "cli.h"
#include "json.h"
#include "progress.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int run(int argc, char **argv);

static const char help_text[] =
    "usage: felds synth drop [FILE] [--drop NAME] [--out DIR] [--frames A:B | --duration T]\n"
    "                        [--video mkv|mp4|png] [--seed N] [--decimal-comma] [--json]\n"
    "       felds synth campaign [FILE] [--out DIR] [same options]\n\n"
    "The drop as its sensors record it (docs/sensors.md). The flight (felds fly, with the\n"
    "drop's values) is launched at the release, 2 s into the recording; every camera of the\n"
    "experiment (cameras.NAME.*) films it: the probe as a shaded sphere with its motion blur,\n"
    "the tether, the magnet, the wall behind, the LED flash (flash.*), with shot and read\n"
    "noise, in 8-bit grey; the load cells record the SEC's response (felds sec simulate)\n"
    "through their chain (load_cells.*) with noise, at the drop's load_cell_rate.\n"
    "Writes into DIR (default felds-out):\n"
    "  cameras/NAME/video.mkv (FFVHuff, lossless; default), video.mp4 (H.264) or frames/*.png,\n"
    "  cameras/NAME/camera.yaml (K, distortion, R, t, P), cameras/NAME/truth.csv (frame, t_s,\n"
    "  u_px, v_px, radius_px, x_m, y_m, z_m: the probe's centre in frames that show it),\n"
    "  loadcells.txt (LabVIEW measurement file, volts; --decimal-comma as an Italian-locale\n"
    "  LabVIEW writes it), loadcells_truth.csv (t_s, cell_force_N, cell_2_force_N, ...:\n"
    "  each cell's force without noise),\n"
    "  loadcells_truth.json (events, modes), trajectory.csv (t_s on the recording's clock).\n"
    "The cameras record from the release to 0.2 s after the flight ends (--duration T: for T\n"
    "from the release); --frames A:B keeps frames A to B-1 of each camera's clip. The noise\n"
    "follows --seed (default 1); the frames are the same for any number of threads.\n"
    "Beside each clip, calibration.csv (x_m, y_m, z_m, u_px, v_px): a target at known\n"
    "points seen with 0.3 px of noise.\n"
    "JSON: {t_release_s, t_impact_s, outcome, impact_speed_m_s, flash_s, loadcell_samples,\n"
    "cameras:[{name, frames, first_frame, t_first_s, probe_frames, media}]}.\n\n"
    "campaign: every drop of FILE, each into DIR/NAME as above (--set applies to every drop,\n"
    "over its own values), and DIR/campaign.yaml: the experiment with each drop's\n"
    "recordings naming its folder. JSON: {drops:[{drop, outcome, t_impact_s, cameras}]}.\n";

const struct cli_command cli_synth_command = {
    "synth", run, "recordings of a simulated drop: cameras and load cells", help_text};

enum { OPT_DROP = OPT_FIRST_COMMAND_OPTION, OPT_FRAMES, OPT_DURATION, OPT_VIDEO, OPT_SEED,
       OPT_COMMA };
/* The options both sub-commands take. */
#define SYNTH_OPTIONS                                                                              \
    {"frames", required_argument, NULL, OPT_FRAMES},                                              \
        {"duration", required_argument, NULL, OPT_DURATION},                                      \
        {"video", required_argument, NULL, OPT_VIDEO}, {"seed", required_argument, NULL, OPT_SEED}, \
        {"decimal-comma", no_argument, NULL, OPT_COMMA}

static int parse_frames(const char *text, struct felds_synth_options *opt)
{
    char *end;
    errno = 0;
    long a = strtol(text, &end, 10);
    if (end == text || *end != ':' || errno)
        return cli_usage(&cli_synth_command, "--frames: A:B with whole numbers (got '%s')", text);
    const char *b_text = end + 1;
    long b = strtol(b_text, &end, 10);
    if (end == b_text || *end || errno || a < 0 || b <= a)
        return cli_usage(&cli_synth_command, "--frames: A:B needs 0 <= A < B (got '%s')", text);
    opt->first_frame = a, opt->last_frame = b;
    return 0;
}

static int parse_video(const char *text, struct felds_synth_options *opt)
{
    static const char *const names[] = {"mkv", "mp4", "png"};
    for (int i = 0; i < 3; i++)
        if (strcmp(text, names[i]) == 0) {
            opt->video = (enum felds_synth_video)i;
            return 0;
        }
    return cli_usage(&cli_synth_command, "--video: mkv, mp4 or png (got '%s')", text);
}

static void show_progress(double fraction, void *user)
{
    progress_update(user, fraction);
}

/* The output folder, once the input is known good, is the run's alone. */
/* The folder's refusal, said by cli_make_out_dir already: the library's "not taken" that
 * follows is not said again. */
static int folder_refused;

static int take_folder(const char *dir, void *user)
{
    (void)user;
    return folder_refused = cli_make_out_dir(dir);
}

static void print_json(const struct felds_synth_result *r)
{
    struct json j;
    json_init(&j, stdout);
    json_object_begin(&j, NULL);
    json_number(&j, "t_release_s", r->t_release);
    json_number(&j, "t_impact_s", r->t_impact);
    json_string(&j, "outcome", felds_outcome_name(r->flight.outcome));
    json_number(&j, "impact_speed_m_s", r->flight.impact_speed);
    json_number(&j, "flash_s", r->flash_time);
    json_int(&j, "loadcell_samples", r->loadcell_samples);
    json_array_begin(&j, "cameras");
    for (int i = 0; i < r->n_cameras; i++) {
        const struct felds_synth_camera *c = &r->camera[i];
        json_object_begin(&j, NULL);
        json_string(&j, "name", c->name);
        json_int(&j, "frames", c->frames);
        json_int(&j, "first_frame", c->first);
        json_number(&j, "t_first_s", c->t_first);
        json_int(&j, "probe_frames", c->probe_frames);
        json_string(&j, "media", c->media);
        json_object_end(&j);
    }
    json_array_end(&j);
    json_object_end(&j);
}

static void print_text(const struct felds_synth_result *r, const char *dir)
{
    printf("%s; release at %.3f s", felds_outcome_name(r->flight.outcome), r->t_release);
    if (!isnan(r->t_impact))
        printf(", impact at %.4f s and %.4f m/s", r->t_impact, r->flight.impact_speed);
    printf("\nload cells: %ld samples in %s/loadcells.txt\n", r->loadcell_samples, dir);
    for (int i = 0; i < r->n_cameras; i++) {
        const struct felds_synth_camera *c = &r->camera[i];
        printf("%-10s %5ld frames from %.4f s, the probe in %ld: %s\n", c->name, c->frames,
               c->t_first, c->probe_frames, c->media);
    }
}

/* The options synth's sub-commands share (and drop's --drop when drop_name is given):
 * 0, or the exit code to return. */
static int parse_options(int argc, char **argv, const struct option *options,
                         struct cli_common *co, struct felds_synth_options *opt,
                         const char **drop_name)
{
    felds_synth_options_default(opt);
    int c, code, seed;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_synth_command, co, &c)) ==
           CLI_OPTION) {
        int bad = 0;
        if (c == OPT_DROP)
            *drop_name = optarg;
        else if (c == OPT_FRAMES)
            bad = parse_frames(optarg, opt);
        else if (c == OPT_DURATION)
            bad = cli_quantity("duration", optarg, "s", &opt->duration) ||
                  (!(opt->duration > 0) && cli_usage(&cli_synth_command, "--duration must be > 0"));
        else if (c == OPT_VIDEO)
            bad = parse_video(optarg, opt);
        else if (c == OPT_SEED)
            bad = cli_count("seed", optarg, &seed), opt->seed = (unsigned long long)seed;
        else
            opt->decimal_comma = 1;
        if (bad)
            return 2;
    }
    if (code != CLI_DONE)
        return code;
    if (opt->last_frame >= 0 && !isnan(opt->duration))
        return cli_usage(&cli_synth_command, "--frames and --duration exclude each other");
    return 0;
}

static int drop_command(int argc, char **argv)
{
    static const struct option options[] = {{"drop", required_argument, NULL, OPT_DROP},
                                            SYNTH_OPTIONS, CLI_COMMON_OPTIONS, {0, 0, 0, 0}};
    struct cli_common co = {.out_dir = "felds-out"};
    struct felds_synth_options opt;
    const char *drop_name = NULL;
    int code = parse_options(argc, argv, options, &co, &opt, &drop_name);
    if (code != 0)
        return code;
    const char *file;
    if (cli_experiment_argument(&cli_synth_command, argc, argv, &file))
        return 2;
    static struct felds_config cfg;
    if ((code = cli_load_experiment(file, drop_name, &co, &cfg)) != 0)
        return code;
    struct progress pg;
    progress_start(&pg, "synth", co.quiet || co.json);
    opt.progress = show_progress, opt.ready = take_folder, opt.user = &pg;
    static struct felds_synth_result res;
    struct felds_error err;
    felds_error_clear(&err);
    const struct felds_drop *drop = drop_name ? felds_config_find_drop(&cfg, drop_name) : NULL;
    int st = felds_synth_drop(&cfg, drop, co.out_dir, &opt, &res, &err);
    progress_finish(&pg);
    if (st != FELDS_OK)
        return folder_refused ? folder_refused : cli_report(&err);
    if (co.json)
        print_json(&res);
    else
        print_text(&res, co.out_dir);
    return 0;
}

static int campaign_command(int argc, char **argv)
{
    static const struct option options[] = {SYNTH_OPTIONS, CLI_COMMON_OPTIONS, {0, 0, 0, 0}};
    struct cli_common co = {.out_dir = "felds-out"};
    struct felds_synth_options opt;
    int code = parse_options(argc, argv, options, &co, &opt, NULL);
    if (code != 0)
        return code;
    const char *file;
    if (cli_experiment_argument(&cli_synth_command, argc, argv, &file))
        return 2;
    static struct felds_config base;
    struct felds_error err;
    felds_error_clear(&err);
    if ((file ? felds_config_load_file(&base, file, &err) : felds_config_default(&base, &err)) !=
        FELDS_OK)
        return cli_report(&err);
    struct progress pg;
    progress_start(&pg, "synth", co.quiet || co.json);
    opt.progress = show_progress, opt.ready = take_folder, opt.user = &pg;
    static struct felds_synth_result res[FELDS_MAX_DROPS];
    int st = felds_synth_campaign(&base, co.sets, co.nsets, co.out_dir, &opt, res, &err);
    progress_finish(&pg);
    if (st != FELDS_OK)
        return folder_refused ? folder_refused : cli_report(&err);
    struct json j;
    if (co.json) {
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_array_begin(&j, "drops");
    }
    for (int i = 0; i < base.n_drops; i++) {
        if (co.json) {
            json_object_begin(&j, NULL);
            json_string(&j, "drop", base.drops[i].name);
            json_string(&j, "outcome", felds_outcome_name(res[i].flight.outcome));
            json_number(&j, "t_impact_s", res[i].t_impact);
            json_int(&j, "cameras", res[i].n_cameras);
            json_object_end(&j);
        } else {
            printf("%-8s %s", base.drops[i].name, felds_outcome_name(res[i].flight.outcome));
            if (!isnan(res[i].t_impact))
                printf(", impact at %.4f s", res[i].t_impact);
            printf(": %s/%s\n", co.out_dir, base.drops[i].name);
        }
    }
    if (co.json) {
        json_array_end(&j);
        json_object_end(&j);
    } else {
        printf("campaign file: %s/campaign.yaml\n", co.out_dir);
    }
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"drop", drop_command},
                                                 {"campaign", campaign_command}};
    return cli_dispatch(&cli_synth_command, subs, 2, argc, argv);
}
