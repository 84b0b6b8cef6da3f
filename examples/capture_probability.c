/* Example: the capture probability of the built-in FELDs drop 1 under a launch-speed
 * dispersion, by a Monte Carlo that keeps a checkpoint journal (run it twice: the second run
 * resumes from capture.ckpt and gives the same answer), and drop 2's flight, both through
 * the pot core's force table from the on-disk cache.
 * Build against an installed felds: cc capture_probability.c $(pkg-config --cflags --libs felds) */
#include <felds/felds.h>
#include <stdio.h>

static int fail(const struct felds_error *err)
{
    char msg[1024];
    fprintf(stderr, "%s\n", felds_error_format(err, msg, sizeof msg));
    return 1;
}

int main(int argc, char **argv)
{
    const char *checkpoint = argc > 1 ? argv[1] : "capture.ckpt";
    struct felds_config cfg;
    struct felds_error err;
    /* the pot core's force table, which the FEM makes in some seconds, is kept in a cache
     * beside the checkpoint: the first flight makes it, every later one reads it */
    if (felds_cache_set_dir("felds-cache", &err) != FELDS_OK ||
        felds_config_default(&cfg, &err) != FELDS_OK)
        return fail(&err);

    /* drop 2 of Table 4.1 (file < drop < overrides), one flight */
    struct felds_config drop2 = cfg;
    struct felds_flight f;
    struct felds_flight_result r;
    if (felds_config_apply_drop(&drop2, "drop2", &err) != FELDS_OK ||
        felds_config_finish(&drop2, &err) != FELDS_OK ||
        felds_flight_from_config(&drop2, NULL, &f, &err) != FELDS_OK)
        return fail(&err);
    int st = felds_fly(&f, 1e-9, NULL, NULL, &r, &err);
    felds_flight_free(&f);
    if (st != FELDS_OK)
        return fail(&err);
    printf("drop2: %s, launched at %.4f m/s, contact at %.4f m/s\n", felds_outcome_name(r.outcome),
           r.launch_speed, r.impact_speed);

    /* 2000 launches of drop 1 with a uniform speed from 0.1 to 0.8 m/s */
    struct felds_study s = {.runs = 2000, .seed = 1, .rtol = 1e-6};
    if (felds_study_axis_parse("gun.speed=uniform:0.1:0.8", 1, &s.axes[s.naxes++], &err) !=
        FELDS_OK)
        return fail(&err);
    struct felds_study_tally t;
    if (felds_study_run(&cfg, &s, 1, checkpoint, NULL, NULL, &t, &err) != FELDS_OK)
        return fail(&err);
    printf("%ld runs: p_docked %.4f (95 %% interval %.4f..%.4f), %ld escaped\n", t.runs,
           t.p_docked, t.ci95[0], t.ci95[1], t.count[FELDS_ESCAPED]);
    return 0;
}
