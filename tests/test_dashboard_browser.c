/* test_dashboard_browser: the dashboard in a real browser.  Starts two real
 * daemons (one plain, one with --api-key) and runs tests/browser/
 * dashboard_test.py, which drives Debian's headless Chromium through
 * python3-selenium and chromium-driver (installed by scripts/deps.sh) and
 * compares what the page shows with the daemon's answers to the same
 * requests: the Purcell H_x map in minimum-perturbation coordinates (grid,
 * values, loop and junction counts), the optimal gait's X, a polyline
 * clicked onto the map, the sweep's first extremum, the swimmer's animation,
 * the URL state, the API-key prompt (wrong, then right key) and /docs.
 * Screenshots of every view are kept in BUILD/browser/ (next to BUILD/tests/).
 *
 * Built and run only in the plain build (the Makefile leaves it out of the
 * sanitizer build): the browser is the same either way and slow to start. */
#include <limits.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmocka.h>

#include "daemon.h"

static char self_[PATH_MAX];

/* A file next to openapi.yaml's directory (the repository root). */
static void repo_path(const char *rel, char *out, size_t n)
{
    const char *doc = getenv("GAITD_OPENAPI");
    const char *slash = doc ? strrchr(doc, '/') : NULL;
    if (slash)
        snprintf(out, n, "%.*s/%s", (int)(slash - doc), doc, rel);
    else
        snprintf(out, n, "%s", rel);
}

/* BUILD/browser for a test binary at BUILD/tests/test_dashboard_browser. */
static void shots_dir(char *out, size_t n)
{
    char buf[PATH_MAX];
    if (!realpath(self_, buf))
        snprintf(buf, sizeof buf, "%s", self_);
    char *s = strrchr(buf, '/');
    if (s)
        *s = '\0';
    s = strrchr(buf, '/');
    if (s)
        *s = '\0';
    else
        snprintf(buf, sizeof buf, ".");
    size_t l = strlen(buf);
    if (l + sizeof "/browser" > n)
        l = n - sizeof "/browser";
    memcpy(out, buf, l);
    memcpy(out + l, "/browser", sizeof "/browser");
}

static void test_dashboard_in_chromium(void **state)
{
    (void)state;
    const char *key = "dashboard-test-key";
    td_daemon_t plain, keyed;
    assert_int_equal(td_daemon_start(&plain, "--workers 2 --cache :memory:"), 0);
    char flags[128];
    snprintf(flags, sizeof flags, "--workers 1 --cache :memory: --api-key %s", key);
    assert_int_equal(td_daemon_start(&keyed, flags), 0);

    char script[PATH_MAX], shots[PATH_MAX];
    repo_path("tests/browser/dashboard_test.py", script, sizeof script);
    shots_dir(shots, sizeof shots);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        /* Debian's python3 (python3-selenium), whatever python3 is on PATH. */
        execl("/usr/bin/python3", "python3", script, plain.base_url, keyed.base_url, key, shots,
              (char *)NULL);
        perror("exec /usr/bin/python3");
        _exit(127);
    }
    int status = 0;
    assert_int_equal(waitpid(pid, &status, 0), pid);
    int ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
    if (!ok)
        fprintf(stderr, "dashboard_test.py failed (status %d); screenshots in %s\n", status, shots);
    assert_int_equal(td_daemon_stop(&keyed), 0);
    assert_int_equal(td_daemon_stop(&plain), 0);
    assert_true(ok);
}

int main(int argc, char **argv)
{
    (void)argc;
    snprintf(self_, sizeof self_, "%s", argv[0]);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dashboard_in_chromium),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
