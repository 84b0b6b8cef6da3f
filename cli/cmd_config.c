/* felds CLI — `felds config show|check`: the experiment file as felds reads it. */
#include "cli.h"
#include "json.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char help_text[] =
    "usage: felds config show [FILE] [--set key=value ...]\n"
    "       felds config check FILE [--set key=value ...] [--json]\n\n"
    "show   prints the experiment (FILE, or the built-in FELDs 2014 set-up) as YAML, with\n"
    "       defaults filled in and derived values resolved; the output is itself a valid\n"
    "       experiment file.\n"
    "check  reads FILE and reports the first problem as FILE:LINE: key: message (exit 2),\n"
    "       or that it is valid (exit 0).\n\n"
    "options:\n"
    "  --set key.path=value  override one value, as in a file (\"34 cm\"); repeatable\n"
    "  --json                check: print {\"valid\":true,\"file\":...} on success\n"
    "  --help                this text\n\n"
    "Keys, units and defaults: docs/experiment-files.md.\n";

static int run(int argc, char **argv);

const struct cli_command cli_config_command = {"config", run, "show or check an experiment file",
                                               help_text};

static int parse(int argc, char **argv, struct cli_common *co, const char **file)
{
    static const struct option options[] = {CLI_COMMON_OPTIONS, {0, 0, 0, 0}};
    int c, code;
    cli_options_begin();
    while ((code = cli_next_option(argc, argv, options, &cli_config_command, co, &c)) ==
           CLI_OPTION) {
    }
    if (code != CLI_DONE)
        return code;
    if (cli_experiment_argument(&cli_config_command, argc, argv, file))
        return 2;
    return -1;
}

static int show(int argc, char **argv)
{
    struct cli_common co = {0};
    const char *file = NULL;
    int code = parse(argc, argv, &co, &file);
    if (code >= 0)
        return code;
    struct felds_config cfg;
    if ((code = cli_load_experiment(file, NULL, &co, &cfg)) != 0)
        return code;
    char *yaml;
    struct felds_error err;
    felds_error_clear(&err);
    if (felds_config_to_yaml(&cfg, &yaml, &err) != FELDS_OK)
        return cli_report(&err);
    fputs(yaml, stdout);
    felds_config_yaml_free(yaml);
    return 0;
}

static int check(int argc, char **argv)
{
    struct cli_common co = {0};
    const char *file = NULL;
    int code = parse(argc, argv, &co, &file);
    if (code >= 0)
        return code;
    if (!file)
        return cli_usage(&cli_config_command, "config check needs a FILE");
    struct felds_config cfg;
    if ((code = cli_load_experiment(file, NULL, &co, &cfg)) != 0)
        return code;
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
