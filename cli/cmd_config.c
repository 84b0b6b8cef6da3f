/* felds CLI — `felds config show|check`: the experiment file as felds reads it. */
#include "cli.h"
#include "json.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char help_text[] =
    "usage: felds config show [FILE] [--set key=value ...] [--sources]\n"
    "       felds config check FILE [--set key=value ...] [--json]\n\n"
    "show   prints the experiment (FILE, or the built-in FELDs 2014 set-up) as YAML, with\n"
    "       defaults filled in and derived values resolved; the output is itself a valid\n"
    "       experiment file. --sources adds after each value where it came from: its line\n"
    "       in the file with the comment there (the built-in file's cite the thesis or say\n"
    "       \"assumed\" and what the value was chosen to match), or derived, default, --set.\n"
    "check  reads FILE and reports the first problem as FILE:LINE: key: message (exit 2),\n"
    "       a file it names that cannot be read among them, or that it is valid (exit 0).\n\n"
    "options:\n"
    "  --set key.path=value  override one value, as in a file (\"34 cm\"); repeatable\n"
    "  --json                check: print {\"valid\":true,\"file\":...} on success\n"
    "  --help                this text\n\n"
    "Keys, units and defaults: docs/experiment-files.md.\n";

static int run(int argc, char **argv);

const struct cli_command cli_config_command = {"config", run, "show or check an experiment file",
                                               help_text};

enum { OPT_SOURCES = OPT_FIRST_COMMAND_OPTION };

/* The options; *sources (NULL for check, which has none) is set by --sources. */
static int parse(int argc, char **argv, struct cli_common *co, const char **file, int *sources)
{
    static const struct option options[] = {
        {"sources", no_argument, NULL, OPT_SOURCES}, CLI_COMMON_OPTIONS, {0, 0, 0, 0}};
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_config_command, co, &c)) ==
           CLI_OPTION) {
        if (!sources)
            return cli_usage(&cli_config_command, "--sources goes with config show");
        *sources = 1;
    }
    if (code != CLI_DONE)
        return code;
    if (cli_experiment_argument(&cli_config_command, argc, argv, file))
        return 2;
    return -1;
}

/* The whole text of the experiment file (loaded and checked already), or NULL. */
static char *file_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    char *text = NULL;
    long n = -1;
    if (f && fseek(f, 0, SEEK_END) == 0 && (n = ftell(f)) >= 0 && fseek(f, 0, SEEK_SET) == 0 &&
        (text = malloc((size_t)n + 1)) && fread(text, 1, (size_t)n, f) == (size_t)n)
        text[n] = '\0';
    else
        free(text), text = NULL;
    if (f)
        fclose(f);
    return text;
}

static int show(int argc, char **argv)
{
    struct cli_common co = {0};
    const char *file = NULL;
    int sources = 0, code = parse(argc, argv, &co, &file, &sources);
    if (code >= 0)
        return code;
    struct felds_config cfg;
    if ((code = cli_load_experiment(file, NULL, &co, &cfg)) != 0)
        return code;
    char *yaml, *text = sources && file ? file_text(file) : NULL;
    const char *source = !sources ? NULL : file ? text : felds_config_builtin_yaml();
    if (sources && !source)
        return cli_usage(&cli_config_command, "%s: cannot read it again", file);
    struct felds_error err;
    felds_error_clear(&err);
    int st = felds_config_to_yaml_sources(&cfg, source, &yaml, &err);
    free(text);
    if (st != FELDS_OK)
        return cli_report(&err);
    fputs(yaml, stdout);
    felds_config_yaml_free(yaml);
    return 0;
}

/* The tables the experiment names read as the commands will read them: a B-H curve whose H
 * decreases or a force table that is not one is found here, not by the first flight. */
static int check_tables(const struct felds_config *cfg, struct felds_error *err)
{
    const char *bh[2] = {cfg->magnet.core.material == FELDS_CORE_TABLE ? cfg->magnet.core.bh_table
                                                                        : "",
                         cfg->probe.bh_table};
    char path[2 * FELDS_CONFIG_PATH_MAX + 2];
    int st = FELDS_OK;
    for (int i = 0; i < 2 && st == FELDS_OK; i++) {
        struct felds_bh curve;
        if (bh[i][0] && (st = felds_config_path(cfg, bh[i], path, sizeof path)) == FELDS_OK &&
            (st = felds_bh_read_csv(&curve, path, err)) == FELDS_OK)
            felds_bh_free(&curve);
    }
    if (st == FELDS_OK && cfg->magnet.model == FELDS_MAGNET_TABLE &&
        (st = felds_config_path(cfg, cfg->magnet.table.file, path, sizeof path)) == FELDS_OK) {
        struct felds_force_table t;
        if ((st = felds_force_table_read_csv(&t, path, err)) == FELDS_OK)
            felds_force_table_free(&t);
    }
    if (st == FELDS_OK && cfg->tether.friction_table[0] &&
        (st = felds_config_path(cfg, cfg->tether.friction_table, path, sizeof path)) == FELDS_OK) {
        struct felds_series series;
        if ((st = felds_series_read_csv(&series, path, "t", "s", "friction", "N", err)) == FELDS_OK)
            felds_series_free(&series);
    }
    return st == FELDS_ERR_INVALID && !err->message[0]
               ? felds_error_set(err, st, "a table's path is too long")
               : st;
}

static int check(int argc, char **argv)
{
    struct cli_common co = {0};
    const char *file = NULL;
    int code = parse(argc, argv, &co, &file, NULL);
    if (code >= 0)
        return code;
    if (!file)
        return cli_usage(&cli_config_command, "config check needs a FILE");
    struct felds_config cfg;
    if ((code = cli_load_experiment(file, NULL, &co, &cfg)) != 0)
        return code;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_config_check_files(&cfg, &err) != FELDS_OK || check_tables(&cfg, &err) != FELDS_OK)
        return cli_report(&err);
    if (co.json) {
        struct json j;
        json_init(&j, stdout);
        json_object_begin(&j, NULL);
        json_bool(&j, "valid", 1);
        json_string(&j, "file", file);
        json_int(&j, "drops", cfg.n_drops);
        json_int(&j, "cameras", cfg.n_cameras);
        json_object_end(&j);
    } else {
        printf("%s: valid felds experiment (%d drops, %d cameras)\n", file, cfg.n_drops,
               cfg.n_cameras);
    }
    return 0;
}

static int run(int argc, char **argv)
{
    static const struct cli_subcommand subs[] = {{"show", show}, {"check", check}};
    return cli_dispatch(&cli_config_command, subs, 2, argc, argv);
}
