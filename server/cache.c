/* cache: SQLite answer cache and blob store behind in-memory LRUs (see cache.h).
 *
 * Failure model.  SQLite is an optimisation here, never a dependency: every
 * failure ends in "compute without it", and the cache comes back by itself.
 *   - busy/locked past the busy timeout (another process writing): that one
 *     operation is skipped, counted and logged.  Within one process writers
 *     never meet in SQLite: write transactions take write_mu first.
 *   - anything else (corrupt, unreadable, unwritable file, I/O error): the
 *     cache is degraded, every connection to the file is closed, and the
 *     maintenance thread retries with exponential backoff (RETRY_MIN_S up to
 *     RETRY_MAX_S), reopening the file when it works again.
 *   - the file deleted or replaced: noticed within one maintenance tick and
 *     recreated; the -wal and -shm left by a deleted file are removed first
 *     (they belong to the old file; SQLite would apply them to the new one).
 *   - an unwritable file (chattr +i, read-only mount): the -shm wal-index is a
 *     shared writable mapping, and a write fault on a page of an immutable
 *     file is SIGBUS on Linux (ext4_page_mkwrite), not an error code.  So each
 *     operation first checks that the files are writable (access(2)), the
 *     database is never memory-mapped (mmap_size=0), a degraded connection
 *     closes without its checkpoint, and a write fault that still lands in
 *     the race between that check and SQLite's write is caught by on_sigbus,
 *     which gives the faulting page a private copy so the write completes in
 *     this process only; the cache then degrades at once.
 *   - a row whose stored SHA-256 (of key and body) does not match is a miss,
 *     counted in gaitd_cache_checksum_failures_total; the recomputed answer
 *     overwrites it.  Rows of a cache file from before the checksum column
 *     have none: they are misses too, and are overwritten the same way. */
#define _GNU_SOURCE
#include "cache.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sqlite3.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/file.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "log.h"
#include "memlru.h"
#include "metrics.h"
#include "sha256.h"

enum { ST_GET, ST_PUT, ST_BYTES, ST_OLDEST, ST_DEL_ANSWER, ST_DEL_BLOB, ST_TOUCH, ST_TOUCH_BLOB,
       ST_BGET, ST_BPUT, ST_BEGIN, ST_COMMIT, ST_ROLLBACK, ST_N };

static const char *const sql_text[ST_N] = {
    [ST_GET] = "SELECT body, sum FROM answers WHERE key = ?1",
    /* A conflict replaces the row: a recomputed answer overwrites one whose
     * checksum failed (identical answers from two daemons change nothing). */
    [ST_PUT] = "INSERT INTO answers(key, body, size, atime, sum) VALUES(?1, ?2, ?3, ?4, ?5) "
               "ON CONFLICT(key) DO UPDATE SET body = excluded.body, size = excluded.size, "
               "atime = excluded.atime, sum = excluded.sum",
    [ST_BYTES] = "SELECT value FROM meta WHERE name = 'bytes'",
    /* The least recently used rows of both tables, oldest first. */
    [ST_OLDEST] = "SELECT t, key, size FROM (SELECT 0 AS t, key, size, atime FROM answers"
                  " UNION ALL SELECT 1 AS t, key, size, atime FROM blobs) ORDER BY atime LIMIT 32",
    [ST_DEL_ANSWER] = "DELETE FROM answers WHERE key = ?1",
    [ST_DEL_BLOB] = "DELETE FROM blobs WHERE key = ?1",
    [ST_TOUCH] = "UPDATE answers SET atime = ?2 WHERE key = ?1 AND atime < ?2",
    [ST_TOUCH_BLOB] = "UPDATE blobs SET atime = ?2 WHERE key = ?1 AND atime < ?2",
    [ST_BGET] = "SELECT data, sum FROM blobs WHERE key = ?1",
    [ST_BPUT] = "INSERT INTO blobs(key, data, size, atime, sum) VALUES(?1, ?2, ?3, ?4, ?5) "
                "ON CONFLICT(key) DO UPDATE SET data = excluded.data, size = excluded.size, "
                "atime = excluded.atime, sum = excluded.sum",
    [ST_BEGIN] = "BEGIN IMMEDIATE",
    [ST_COMMIT] = "COMMIT",
    [ST_ROLLBACK] = "ROLLBACK",
};

/* `sum` is the SHA-256 of key, "\n" and body (row_sum): the key is in it so
 * that two rows swapping bodies (and sums) are caught as well. */
static const char *const schema_sql =
    "CREATE TABLE IF NOT EXISTS answers(key TEXT PRIMARY KEY, body BLOB NOT NULL,"
    " size INTEGER NOT NULL, atime REAL NOT NULL, sum BLOB);"
    "CREATE INDEX IF NOT EXISTS answers_atime ON answers(atime);"
    "CREATE TABLE IF NOT EXISTS blobs(key TEXT PRIMARY KEY, data BLOB NOT NULL,"
    " size INTEGER NOT NULL, atime REAL NOT NULL, sum BLOB);"
    "CREATE INDEX IF NOT EXISTS blobs_atime ON blobs(atime);"
    "CREATE TABLE IF NOT EXISTS meta(name TEXT PRIMARY KEY, value INTEGER NOT NULL);"
    "INSERT OR IGNORE INTO meta(name, value) VALUES('bytes', 0);"
    "CREATE TRIGGER IF NOT EXISTS answers_ins AFTER INSERT ON answers BEGIN"
    " UPDATE meta SET value = value + NEW.size WHERE name = 'bytes'; END;"
    "CREATE TRIGGER IF NOT EXISTS answers_del AFTER DELETE ON answers BEGIN"
    " UPDATE meta SET value = value - OLD.size WHERE name = 'bytes'; END;"
    "CREATE TRIGGER IF NOT EXISTS answers_upd AFTER UPDATE OF size ON answers BEGIN"
    " UPDATE meta SET value = value + NEW.size - OLD.size WHERE name = 'bytes'; END;"
    "CREATE TRIGGER IF NOT EXISTS blobs_ins AFTER INSERT ON blobs BEGIN"
    " UPDATE meta SET value = value + NEW.size WHERE name = 'bytes'; END;"
    "CREATE TRIGGER IF NOT EXISTS blobs_del AFTER DELETE ON blobs BEGIN"
    " UPDATE meta SET value = value - OLD.size WHERE name = 'bytes'; END;"
    "CREATE TRIGGER IF NOT EXISTS blobs_upd AFTER UPDATE OF size ON blobs BEGIN"
    " UPDATE meta SET value = value + NEW.size - OLD.size WHERE name = 'bytes'; END;";

/* One per thread that touches SQLite.  mu is held while the owner uses it,
 * so the maintenance thread can close it from outside (degrade). */
typedef struct dbconn {
    pthread_mutex_t mu;
    sqlite3 *db;
    sqlite3_stmt *st[ST_N];
    int gen;
    struct dbconn *next;
} dbconn_t;

typedef enum { MODE_OFF = 0, MODE_FILE, MODE_MEMORY } mode_t_;

static mode_t_ mode;
static char uri[1200];
static char file_path[1024], wal_path[1040], shm_path[1040], dir_path[1024];
static int open_flags;
static double cap_bytes;
static int sql_broken;                 /* atomic: degraded, SQLite not used */
static int sql_gen;                    /* atomic: bumped to make threads reopen */
static int close_pending;              /* atomic: maintenance must close every connection */
static int legacy_logged;
static pthread_mutex_t conns_mu = PTHREAD_MUTEX_INITIALIZER;
static dbconn_t *conns;                /* every connection, for closing */
static __thread dbconn_t *tl_conn;
static dbconn_t *holder;               /* keeps a :memory: database alive */
static srv_memlru_t *front, *blob_mem;
static ino_t file_ino;
static dev_t file_dev;
/* In-process writers queue here instead of in SQLite's busy handler, whose
 * sleeps let a waiter lose the lock to others until its timeout passes. */
static pthread_mutex_t write_mu = PTHREAD_MUTEX_INITIALIZER;

/* Degraded state and the next retry (state_mu). */
#define RETRY_MIN_S 0.25
#define RETRY_MAX_S 10.0
static pthread_mutex_t state_mu = PTHREAD_MUTEX_INITIALIZER;
static double retry_at, retry_delay = RETRY_MIN_S;
/* The backoff is reset only after the cache stayed up this long, so a file
 * that opens but fails on use is not retried every RETRY_MIN_S forever. */
#define STABLE_S 60.0
static double recovered_at;
static char degrade_reason[160];

/* Touched keys waiting for an access-time update (kind 0 answer, 1 blob). */
#define TOUCH_CAP 4096
static pthread_mutex_t touch_mu = PTHREAD_MUTEX_INITIALIZER;
static char (*touch_keys)[65];
static unsigned char *touch_kind;
static size_t n_touch;
static unsigned touch_flushes;         /* atomic: batches taken (flush_touches) and queues made */
static pthread_t maint_thread;
static int maint_started, maint_stop;
static pthread_mutex_t maint_mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t maint_cv = PTHREAD_COND_INITIALIZER;

/* A lookup runs on an HTTP thread: wait for a lock only briefly (a miss
 * costs a computation, a long wait blocks every request on that thread).
 * A worker stores before it answers, so its wait is bounded too.  Only
 * other processes hold the lock that long (write_mu serialises this one's). */
#define LOOKUP_BUSY_MS 100
#define STORE_BUSY_MS 500

static int broken(void) { return __atomic_load_n(&sql_broken, __ATOMIC_ACQUIRE); }

static void wake_maintenance(void)
{
    pthread_mutex_lock(&maint_mu);
    pthread_cond_signal(&maint_cv);
    pthread_mutex_unlock(&maint_mu);
}

/* Stop using SQLite until a retry succeeds: counted, logged when it starts,
 * every connection closed by the maintenance thread (it waits for each
 * connection's owner to finish its current operation). */
static void degrade_msg(const char *what, const char *sqlite_msg, const char *detail)
{
    srv_metrics_inc(SRV_CTR_CACHE_ERRORS);
    int expected = 0;
    if (!__atomic_compare_exchange_n(&sql_broken, &expected, 1, 0, __ATOMIC_ACQ_REL, __ATOMIC_ACQUIRE))
        return;
    pthread_mutex_lock(&state_mu);
    snprintf(degrade_reason, sizeof degrade_reason, "%s: %s", what, sqlite_msg);
    retry_at = srv_mono_time() + retry_delay;
    double delay = retry_delay;
    pthread_mutex_unlock(&state_mu);
    srv_metrics_set_gauge(SRV_GAUGE_CACHE_DEGRADED, 1);
    srv_log("error", "msg=\"cache disabled, computing without it\" op=%s sqlite=\"%s\" detail=\"%s\" "
            "retry_in_s=%g", what, sqlite_msg, detail ? detail : "", delay);
    __atomic_store_n(&close_pending, 1, __ATOMIC_RELEASE);
    if (maint_started)
        wake_maintenance();
}

static void degrade(sqlite3 *db, int rc, const char *what)
{
    degrade_msg(what, sqlite3_errstr(rc), db ? sqlite3_errmsg(db) : "");
}

/* A transient failure (busy/locked past busy_timeout): skip this operation
 * only, count and log it. */
static void transient(sqlite3 *db, int rc, const char *what)
{
    srv_metrics_inc(SRV_CTR_CACHE_ERRORS);
    srv_metrics_inc(SRV_CTR_CACHE_BUSY);
    srv_log("warn", "msg=\"cache busy past its timeout, skipping it for this request\" op=%s sqlite=\"%s\"",
            what, sqlite3_errstr(rc));
}

static void fail(sqlite3 *db, int rc, const char *what)
{
    int prim = rc & 0xff;
    if (prim == SQLITE_BUSY || prim == SQLITE_LOCKED)
        transient(db, rc, what);
    else
        degrade(db, rc, what);
}

/* ---- write faults on the -shm mapping ---- */

static int shm_fault;                  /* atomic: on_sigbus privatised a page */
static struct sigaction prev_sigbus;
static int sigbus_installed;
static long page_size;

static int hexval(char ch)
{
    if (ch >= '0' && ch <= '9')
        return ch - '0';
    if (ch >= 'a' && ch <= 'f')
        return ch - 'a' + 10;
    return -1;
}

static const char *parse_hex(const char *p, uintptr_t *out)
{
    uintptr_t v = 0;
    int d;
    while ((d = hexval(*p)) >= 0) {
        v = v * 16 + (uintptr_t)d;
        p++;
    }
    *out = v;
    return p;
}

static int ends_with(const char *s, size_t n, const char *suffix)
{
    size_t k = strlen(suffix);
    return n >= k && memcmp(s + n - k, suffix, k) == 0;
}

/* One /proc/self/maps line: does [start, end) hold addr, and is it a SQLite
 * wal-index ("...-shm")?  Sets the mapping's start, file offset and path. */
static int maps_line_is_shm(const char *line, uintptr_t addr, uintptr_t *start, uintptr_t *offset,
                            const char **path)
{
    uintptr_t lo, hi, off;
    const char *p = parse_hex(line, &lo);
    if (*p != '-')
        return 0;
    p = parse_hex(p + 1, &hi);
    if (addr < lo || addr >= hi)
        return 0;
    while (*p == ' ')
        p++;
    while (*p && *p != ' ')              /* perms */
        p++;
    while (*p == ' ')
        p++;
    p = parse_hex(p, &off);
    for (int field = 0; field < 2; field++) {   /* dev, inode */
        while (*p == ' ')
            p++;
        while (*p && *p != ' ')
            p++;
    }
    while (*p == ' ')
        p++;
    size_t n = strlen(p);
    if (!ends_with(p, n, "-shm"))
        return 0;
    *start = lo;
    *offset = off;
    *path = p;
    return 1;
}

/* SIGBUS handler (async-signal-safe calls only: open, read, fstat, mmap,
 * close).  A write fault inside a -shm mapping: map that page again
 * privately (copy-on-write of the file, or zeros past its end) and return,
 * so SQLite's store completes in this process only; shm_fault then makes the
 * cache degrade, closing every connection, before the divergent copy is used
 * for anything but the operation in flight (and every row read is checked
 * against its checksum).  Any other SIGBUS goes to the previous disposition. */
static void on_sigbus(int sig, siginfo_t *si, void *uctx)
{
    (void)uctx;
    uintptr_t addr = (uintptr_t)si->si_addr;
    int fd = open("/proc/self/maps", O_RDONLY | O_CLOEXEC);
    int fixed = 0;
    if (fd >= 0 && page_size > 0) {
        char buf[2048], line[1400];
        size_t ll = 0;
        ssize_t n;
        int done = 0;
        while (!done && (n = read(fd, buf, sizeof buf)) > 0) {
            for (ssize_t i = 0; i < n && !done; i++) {
                if (buf[i] != '\n') {
                    if (ll < sizeof line - 1)
                        line[ll++] = buf[i];
                    continue;
                }
                line[ll] = '\0';
                ll = 0;
                uintptr_t start, off;
                const char *path;
                if (!maps_line_is_shm(line, addr, &start, &off, &path))
                    continue;
                done = 1;
                uintptr_t page = addr & ~(uintptr_t)(page_size - 1);
                off_t file_off = (off_t)(off + (page - start));
                int sfd = open(path, O_RDONLY | O_CLOEXEC);
                struct stat st;
                void *m = MAP_FAILED;
                if (sfd >= 0 && fstat(sfd, &st) == 0 && file_off + page_size <= st.st_size)
                    m = mmap((void *)page, (size_t)page_size, PROT_READ | PROT_WRITE,
                             MAP_PRIVATE | MAP_FIXED, sfd, file_off);
                if (m == MAP_FAILED)
                    m = mmap((void *)page, (size_t)page_size, PROT_READ | PROT_WRITE,
                             MAP_PRIVATE | MAP_FIXED | MAP_ANONYMOUS, -1, 0);
                if (sfd >= 0)
                    close(sfd);
                fixed = m != MAP_FAILED;
            }
        }
        close(fd);
    }
    if (fixed) {
        __atomic_store_n(&shm_fault, 1, __ATOMIC_RELEASE);
        return;
    }
    /* Not ours: the previous disposition handles the re-executed fault. */
    sigaction(sig, &prev_sigbus, NULL);
}

static void install_sigbus(void)
{
    if (sigbus_installed)
        return;
    page_size = sysconf(_SC_PAGESIZE);
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_sigaction = on_sigbus;
    sa.sa_flags = SA_SIGINFO;
    sigemptyset(&sa.sa_mask);
    if (sigaction(SIGBUS, &sa, &prev_sigbus) == 0)
        sigbus_installed = 1;
}

static void uninstall_sigbus(void)
{
    if (sigbus_installed)
        sigaction(SIGBUS, &prev_sigbus, NULL);
    sigbus_installed = 0;
}

/* 1 when the database and (if present) its -wal and -shm may be written, and
 * their directory too (SQLite creates the -wal/-shm there).  access(2) sees
 * the immutable flag and read-only mounts, also for root. */
static int files_writable(const char **which)
{
    const char *paths[] = { file_path, wal_path, shm_path, dir_path };
    for (size_t i = 0; i < sizeof paths / sizeof paths[0]; i++)
        if (access(paths[i], W_OK) != 0 && (errno != ENOENT || i == 3)) {
            *which = paths[i];
            return 0;
        }
    return 1;
}

/* ---- connections ---- */

static int exec_schema(sqlite3 *db);

static void conn_close(dbconn_t *c, int skip_checkpoint)
{
    for (int i = 0; i < ST_N; i++)
        sqlite3_finalize(c->st[i]);
    memset(c->st, 0, sizeof c->st);
    if (c->db) {
        /* The last connection of a process checkpoints on close, writing the
         * database and the -shm: not on a file that failed or became unwritable. */
        if (skip_checkpoint)
            sqlite3_db_config(c->db, SQLITE_DBCONFIG_NO_CKPT_ON_CLOSE, 1, (int *)NULL);
        sqlite3_close_v2(c->db);
    }
    c->db = NULL;
}

static int prepare_all(dbconn_t *c)
{
    for (int i = 0; i < ST_N; i++) {
        int rc = sqlite3_prepare_v3(c->db, sql_text[i], -1, SQLITE_PREPARE_PERSISTENT, &c->st[i], NULL);
        if (rc != SQLITE_OK) {
            for (int k = 0; k < ST_N; k++) {
                sqlite3_finalize(c->st[k]);
                c->st[k] = NULL;
            }
            return rc;
        }
    }
    return SQLITE_OK;
}

/* Open with the settings every connection shares. */
static int db_open(sqlite3 **db, int busy_ms)
{
    int rc = sqlite3_open_v2(uri, db, open_flags, NULL);
    if (rc != SQLITE_OK)
        return rc;
    sqlite3_extended_result_codes(*db, 1);
    sqlite3_busy_timeout(*db, busy_ms);
    /* read() reports a truncated or replaced file as an error; a mapping of
     * it would raise SIGBUS instead. */
    sqlite3_exec(*db, "PRAGMA mmap_size=0", NULL, NULL, NULL);
    return SQLITE_OK;
}

static int conn_open(dbconn_t *c)
{
    int rc = db_open(&c->db, LOOKUP_BUSY_MS);
    if (rc != SQLITE_OK) {
        fail(c->db, rc, "open");
        conn_close(c, 1);
        return -1;
    }
    rc = prepare_all(c);
    if ((rc & 0xff) == SQLITE_ERROR) {
        /* No tables (or an older schema): a file deleted while running and
         * recreated empty by this open.  Create the schema, then prepare again. */
        sqlite3_busy_timeout(c->db, STORE_BUSY_MS);
        pthread_mutex_lock(&write_mu);
        rc = exec_schema(c->db);
        pthread_mutex_unlock(&write_mu);
        if (rc == SQLITE_OK)
            rc = prepare_all(c);
    }
    if (rc != SQLITE_OK) {
        fail(c->db, rc, "prepare");
        conn_close(c, 1);
        return -1;
    }
    c->gen = __atomic_load_n(&sql_gen, __ATOMIC_ACQUIRE);
    return 0;
}

/* This thread's connection, locked and (re)opened as needed; NULL when
 * SQLite is off or degraded.  Give it back with conn_release. */
static dbconn_t *conn_acquire(void)
{
    if (mode == MODE_OFF || broken())
        return NULL;
    const char *which = NULL;
    if (mode == MODE_FILE && !files_writable(&which)) {
        degrade_msg("access", strerror(errno), which);
        return NULL;
    }
    dbconn_t *c = tl_conn;
    if (!c) {
        c = calloc(1, sizeof *c);
        if (!c)
            return NULL;
        pthread_mutex_init(&c->mu, NULL);
        pthread_mutex_lock(&conns_mu);
        c->next = conns;
        conns = c;
        pthread_mutex_unlock(&conns_mu);
        tl_conn = c;
    }
    pthread_mutex_lock(&c->mu);
    if (broken()) {
        pthread_mutex_unlock(&c->mu);
        return NULL;
    }
    if (c->db && c->gen != __atomic_load_n(&sql_gen, __ATOMIC_ACQUIRE))
        conn_close(c, 0);
    if (!c->db && conn_open(c) != 0) {
        pthread_mutex_unlock(&c->mu);
        return NULL;
    }
    return c;
}

static void conn_release(dbconn_t *c)
{
    pthread_mutex_unlock(&c->mu);
    if (__atomic_exchange_n(&shm_fault, 0, __ATOMIC_ACQ_REL))
        degrade_msg("write", "write fault on the -shm mapping (file made unwritable?)", shm_path);
}

/* Close every connection (each after its owner's current operation). */
static void close_all(int skip_checkpoint)
{
    pthread_mutex_lock(&conns_mu);
    for (dbconn_t *c = conns; c; c = c->next) {
        pthread_mutex_lock(&c->mu);
        conn_close(c, skip_checkpoint);
        pthread_mutex_unlock(&c->mu);
    }
    pthread_mutex_unlock(&conns_mu);
}

/* Add a column a cache file from an older version lacks. */
static int add_column_if_missing(sqlite3 *db, const char *table, const char *column, const char *decl)
{
    char sql[256];
    snprintf(sql, sizeof sql, "SELECT 1 FROM pragma_table_info('%s') WHERE name = '%s'", table, column);
    sqlite3_stmt *st = NULL;
    int rc = sqlite3_prepare_v2(db, sql, -1, &st, NULL);
    if (rc != SQLITE_OK)
        return rc;
    rc = sqlite3_step(st);
    sqlite3_finalize(st);
    if (rc == SQLITE_ROW)
        return SQLITE_OK;
    if (rc != SQLITE_DONE)
        return rc;
    snprintf(sql, sizeof sql, "ALTER TABLE %s ADD COLUMN %s %s", table, column, decl);
    rc = sqlite3_exec(db, sql, NULL, NULL, NULL);
    if (rc == SQLITE_OK)
        srv_log("info", "msg=\"cache file from an older version: added column\" table=%s column=%s",
                table, column);
    return rc;
}

static int exec_schema(sqlite3 *db)
{
    char *msg = NULL;
    int rc;
    if (mode == MODE_FILE) {
        rc = sqlite3_exec(db, "PRAGMA journal_mode=WAL", NULL, NULL, &msg);
        sqlite3_free(msg);
        msg = NULL;
        if (rc != SQLITE_OK)
            return rc;
        sqlite3_exec(db, "PRAGMA synchronous=NORMAL", NULL, NULL, NULL);
    }
    rc = sqlite3_exec(db, "BEGIN IMMEDIATE", NULL, NULL, NULL);
    if (rc != SQLITE_OK)
        return rc;
    rc = sqlite3_exec(db, schema_sql, NULL, NULL, &msg);
    sqlite3_free(msg);
    if (rc == SQLITE_OK)
        rc = add_column_if_missing(db, "answers", "sum", "BLOB");
    if (rc == SQLITE_OK)
        rc = add_column_if_missing(db, "blobs", "sum", "BLOB");
    if (rc != SQLITE_OK) {
        sqlite3_exec(db, "ROLLBACK", NULL, NULL, NULL);
        return rc;
    }
    return sqlite3_exec(db, "COMMIT", NULL, NULL, NULL);
}

static void remember_inode(void)
{
    struct stat st;
    if (mode == MODE_FILE && stat(file_path, &st) == 0) {
        file_ino = st.st_ino;
        file_dev = st.st_dev;
    }
}

/* With the database file gone, its -wal and -shm are the old file's: SQLite
 * would replay that log into the new empty file ("file is not a database").
 * Under an exclusive lock on the directory, so two daemons recreating the
 * file at once do not remove each other's fresh log. */
static int dir_lock(void)
{
    int fd = open(dir_path, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd >= 0 && flock(fd, LOCK_EX) != 0) {
        close(fd);
        fd = -1;
    }
    return fd;
}

static void dir_unlock(int fd)
{
    if (fd >= 0) {
        flock(fd, LOCK_UN);
        close(fd);
    }
}

static void remove_orphan_logs(void)
{
    struct stat st;
    if (mode != MODE_FILE || stat(file_path, &st) == 0 || errno != ENOENT)
        return;
    if (unlink(wal_path) == 0)
        srv_log("warn", "msg=\"removed the -wal of a deleted cache file\" path=\"%s\"", wal_path);
    unlink(shm_path);
}

/* Set up the schema through a fresh connection (also the :memory: holder).
 * SQLITE_OK, or the failing code with the message in msg. */
static int setup_db(char *msg, size_t msglen)
{
    dbconn_t *c = calloc(1, sizeof *c);
    if (!c) {
        snprintf(msg, msglen, "out of memory");
        return SQLITE_NOMEM;
    }
    int lockfd = mode == MODE_FILE ? dir_lock() : -1;
    remove_orphan_logs();
    int rc = db_open(&c->db, 5000);
    if (rc == SQLITE_OK) {
        pthread_mutex_lock(&write_mu);
        rc = exec_schema(c->db);
        pthread_mutex_unlock(&write_mu);
    }
    if (rc != SQLITE_OK) {
        snprintf(msg, msglen, "%s (%s)", sqlite3_errstr(rc), c->db ? sqlite3_errmsg(c->db) : "");
        conn_close(c, 1);
        free(c);
        dir_unlock(lockfd);
        return rc;
    }
    remember_inode();
    dir_unlock(lockfd);
    if (mode == MODE_MEMORY && !holder) {
        holder = c;
    } else {
        conn_close(c, 0);
        free(c);
    }
    return SQLITE_OK;
}

/* ---- maintenance ---- */

/* A hit queues its key for an access-time update.  A key hit many times
 * in one tick (the usual case: a popular answer) is queued once, so the
 * tick's write transaction stays short; a :memory: database has no WAL and
 * every hit that reaches SQLite waits for that transaction to end. */
static void touch(const char *key, int kind)
{
    if (mode == MODE_OFF || broken())
        return;
    /* The key this thread queued last is still queued when no batch was
     * taken since: a popular answer's hits skip the shared lock. */
    static __thread char last_key[64];
    static __thread int last_kind = -1;
    static __thread unsigned last_flushes;
    unsigned flushes = __atomic_load_n(&touch_flushes, __ATOMIC_ACQUIRE);
    if (last_kind == kind && last_flushes == flushes && memcmp(last_key, key, 64) == 0)
        return;
    pthread_mutex_lock(&touch_mu);
    /* read again under the lock: a batch taken now holds what was queued */
    int queued = n_touch > 0 && touch_kind[n_touch - 1] == (unsigned char)kind &&
                 memcmp(touch_keys[n_touch - 1], key, 64) == 0;
    if (!queued && n_touch < TOUCH_CAP) {
        memcpy(touch_keys[n_touch], key, 64);
        touch_keys[n_touch][64] = '\0';
        touch_kind[n_touch] = (unsigned char)kind;
        n_touch++;
        queued = 1;
    }
    if (queued) {
        memcpy(last_key, key, 64);
        last_kind = kind;
        last_flushes = __atomic_load_n(&touch_flushes, __ATOMIC_ACQUIRE);
    }
    pthread_mutex_unlock(&touch_mu);
}

static int step_done(sqlite3_stmt *st)
{
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    return rc == SQLITE_DONE || rc == SQLITE_ROW ? SQLITE_OK : rc;
}

/* qsort order of queued touches (maintenance thread only). */
static char (*touch_sort_keys)[65];
static unsigned char *touch_sort_kinds;
static int touch_order(const void *a, const void *b)
{
    size_t i = *(const size_t *)a, j = *(const size_t *)b;
    if (touch_sort_kinds[i] != touch_sort_kinds[j])
        return touch_sort_kinds[i] < touch_sort_kinds[j] ? -1 : 1;
    return memcmp(touch_sort_keys[i], touch_sort_keys[j], 64);
}

static void flush_touches(void)
{
    static char keys[TOUCH_CAP][65];
    static unsigned char kinds[TOUCH_CAP];
    pthread_mutex_lock(&touch_mu);
    size_t n = n_touch;
    memcpy(keys, touch_keys, n * sizeof keys[0]);
    memcpy(kinds, touch_kind, n);
    n_touch = 0;
    __atomic_add_fetch(&touch_flushes, 1, __ATOMIC_RELEASE);
    pthread_mutex_unlock(&touch_mu);
    if (!n)
        return;
    /* Keys hit in turn were queued once per turn: update each row once. */
    static size_t order[TOUCH_CAP];
    for (size_t i = 0; i < n; i++)
        order[i] = i;
    touch_sort_keys = keys;
    touch_sort_kinds = kinds;
    qsort(order, n, sizeof order[0], touch_order);
    size_t u = 0;
    static char ukeys[TOUCH_CAP][65];
    static unsigned char ukinds[TOUCH_CAP];
    for (size_t i = 0; i < n; i++) {
        size_t o = order[i];
        if (u > 0 && ukinds[u - 1] == kinds[o] && memcmp(ukeys[u - 1], keys[o], 64) == 0)
            continue;
        memcpy(ukeys[u], keys[o], 65);
        ukinds[u] = kinds[o];
        u++;
    }
    memcpy(keys, ukeys, u * sizeof keys[0]);
    memcpy(kinds, ukinds, u);
    n = u;
    dbconn_t *c = conn_acquire();
    if (!c)
        return;
    sqlite3_busy_timeout(c->db, STORE_BUSY_MS);
    double now = srv_wall_time();
    pthread_mutex_lock(&write_mu);
    int rc = step_done(c->st[ST_BEGIN]);
    if (rc != SQLITE_OK) {
        pthread_mutex_unlock(&write_mu);
        fail(c->db, rc, "touch-begin");
        conn_release(c);
        return;
    }
    for (size_t i = 0; i < n && rc == SQLITE_OK; i++) {
        sqlite3_stmt *st = c->st[kinds[i] ? ST_TOUCH_BLOB : ST_TOUCH];
        sqlite3_bind_text(st, 1, keys[i], 64, SQLITE_STATIC);
        sqlite3_bind_double(st, 2, now);
        rc = step_done(st);
        sqlite3_clear_bindings(st);
    }
    if (rc == SQLITE_OK)
        rc = step_done(c->st[ST_COMMIT]);
    if (rc != SQLITE_OK)
        step_done(c->st[ST_ROLLBACK]);
    pthread_mutex_unlock(&write_mu);
    if (rc != SQLITE_OK)
        fail(c->db, rc, "touch");
    conn_release(c);
}

/* The file deleted or replaced under us: recreate it and make every thread
 * reopen (schema first, then the generation bump: a thread that reopened in
 * between would find a file without tables). */
static void check_file(void)
{
    if (mode != MODE_FILE || broken())
        return;
    struct stat st;
    if (stat(file_path, &st) == 0 && st.st_ino == file_ino && st.st_dev == file_dev)
        return;
    srv_metrics_inc(SRV_CTR_CACHE_ERRORS);
    srv_log("warn", "msg=\"cache file vanished or was replaced; reopening it\" path=\"%s\"", file_path);
    char msg[400];
    if (setup_db(msg, sizeof msg) != SQLITE_OK) {
        degrade_msg("reopen", msg, file_path);
        return;
    }
    __atomic_fetch_add(&sql_gen, 1, __ATOMIC_ACQ_REL);
    srv_log("info", "msg=\"cache reopened\" path=\"%s\"", file_path);
}

/* Degraded and the retry is due: try the file again (writable, opens, has
 * or gets its schema); back off twice as long on failure. */
static void maybe_recover(void)
{
    pthread_mutex_lock(&state_mu);
    int due = srv_mono_time() >= retry_at;
    pthread_mutex_unlock(&state_mu);
    if (!due)
        return;
    char msg[400];
    const char *which = NULL;
    int ok;
    if (mode == MODE_FILE && !files_writable(&which)) {
        snprintf(msg, sizeof msg, "%s: %s", which, strerror(errno));
        ok = 0;
    } else {
        ok = setup_db(msg, sizeof msg) == SQLITE_OK;
    }
    pthread_mutex_lock(&state_mu);
    if (!ok) {
        retry_delay = retry_delay * 2 > RETRY_MAX_S ? RETRY_MAX_S : retry_delay * 2;
        retry_at = srv_mono_time() + retry_delay;
        double delay = retry_delay;
        pthread_mutex_unlock(&state_mu);
        srv_log("warn", "msg=\"cache still unavailable\" detail=\"%s\" retry_in_s=%g", msg, delay);
        return;
    }
    recovered_at = srv_mono_time();
    degrade_reason[0] = '\0';
    pthread_mutex_unlock(&state_mu);
    __atomic_fetch_add(&sql_gen, 1, __ATOMIC_ACQ_REL);
    __atomic_store_n(&sql_broken, 0, __ATOMIC_RELEASE);
    srv_metrics_set_gauge(SRV_GAUGE_CACHE_DEGRADED, 0);
    srv_metrics_inc(SRV_CTR_CACHE_RECOVERIES);
    srv_log("info", "msg=\"cache recovered\" mode=%s path=\"%s\"", srv_cache_mode(),
            mode == MODE_FILE ? file_path : ":memory:");
}

static void update_bytes_gauge(void)
{
    dbconn_t *c = conn_acquire();
    if (!c)
        return;
    sqlite3_busy_timeout(c->db, LOOKUP_BUSY_MS);
    sqlite3_stmt *st = c->st[ST_BYTES];
    if (sqlite3_step(st) == SQLITE_ROW)
        srv_metrics_set_gauge(SRV_GAUGE_CACHE_BYTES, (long)sqlite3_column_int64(st, 0));
    sqlite3_reset(st);
    conn_release(c);
}

static void *maint_main(void *arg)
{
    (void)arg;
    pthread_mutex_lock(&maint_mu);
    while (!maint_stop) {
        struct timespec ts;
        clock_gettime(CLOCK_REALTIME, &ts);
        ts.tv_nsec += 250 * 1000000L;
        if (ts.tv_nsec >= 1000000000L) {
            ts.tv_sec++;
            ts.tv_nsec -= 1000000000L;
        }
        if (!__atomic_load_n(&close_pending, __ATOMIC_ACQUIRE))
            pthread_cond_timedwait(&maint_cv, &maint_mu, &ts);
        pthread_mutex_unlock(&maint_mu);
        if (__atomic_exchange_n(&close_pending, 0, __ATOMIC_ACQ_REL))
            close_all(1);
        if (broken()) {
            maybe_recover();
        } else {
            pthread_mutex_lock(&state_mu);
            if (retry_delay > RETRY_MIN_S && srv_mono_time() - recovered_at > STABLE_S)
                retry_delay = RETRY_MIN_S;
            pthread_mutex_unlock(&state_mu);
            check_file();
            flush_touches();
            update_bytes_gauge();
        }
        pthread_mutex_lock(&maint_mu);
    }
    pthread_mutex_unlock(&maint_mu);
    flush_touches();
    return NULL;
}

void srv_cache_open(const srv_config_t *cfg)
{
    cap_bytes = cfg->cache_max_mb * 1024.0 * 1024.0;
    front = srv_memlru_new(strcmp(cfg->cache, "off") == 0 ? 0 : (size_t)(cfg->front_mem_mb * 1048576.0));
    blob_mem = srv_memlru_new((size_t)(cfg->blob_mem_mb * 1048576.0));
    touch_keys = calloc(TOUCH_CAP, sizeof *touch_keys);
    touch_kind = calloc(TOUCH_CAP, 1);
    /* a new queue: what threads remember having queued is not in it */
    __atomic_add_fetch(&touch_flushes, 1, __ATOMIC_RELEASE);
    sql_broken = 0;
    retry_delay = RETRY_MIN_S;
    if (strcmp(cfg->cache, "off") == 0 || !touch_keys || !touch_kind) {
        mode = MODE_OFF;
        srv_log("info", "msg=\"cache off\"");
        return;
    }
    if (strcmp(cfg->cache, ":memory:") == 0) {
        static int counter;
        mode = MODE_MEMORY;
        /* memdb with a name starting with '/' is one database shared by
         * every connection of the process (a plain :memory: is not). */
        snprintf(uri, sizeof uri, "file:/gaitd-%ld-%d?vfs=memdb", (long)getpid(), ++counter);
        open_flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_URI | SQLITE_OPEN_NOMUTEX;
    } else {
        mode = MODE_FILE;
        snprintf(file_path, sizeof file_path, "%s", cfg->cache);
        snprintf(wal_path, sizeof wal_path, "%s-wal", cfg->cache);
        snprintf(shm_path, sizeof shm_path, "%s-shm", cfg->cache);
        snprintf(dir_path, sizeof dir_path, "%s", cfg->cache);
        char *slash = strrchr(dir_path, '/');
        if (!slash)
            snprintf(dir_path, sizeof dir_path, ".");
        else if (slash == dir_path)
            dir_path[1] = '\0';
        else
            *slash = '\0';
        snprintf(uri, sizeof uri, "%s", cfg->cache);
        open_flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
        install_sigbus();
    }
    char msg[400];
    const char *which = NULL;
    if (mode == MODE_FILE && !files_writable(&which))
        degrade_msg("access", strerror(errno), which);
    else if (setup_db(msg, sizeof msg) != SQLITE_OK)
        degrade_msg("schema", msg, mode == MODE_FILE ? file_path : ":memory:");
    else
        srv_log("info", "msg=\"cache open\" mode=%s path=\"%s\" max_mb=%g",
                mode == MODE_MEMORY ? "memory" : "file", mode == MODE_MEMORY ? ":memory:" : file_path,
                cfg->cache_max_mb);
    maint_stop = 0;
    if (pthread_create(&maint_thread, NULL, maint_main, NULL) == 0)
        maint_started = 1;
}

void srv_cache_close(void)
{
    if (maint_started) {
        pthread_mutex_lock(&maint_mu);
        maint_stop = 1;
        pthread_cond_signal(&maint_cv);
        pthread_mutex_unlock(&maint_mu);
        pthread_join(maint_thread, NULL);
        maint_started = 0;
    }
    int skip_checkpoint = broken();
    pthread_mutex_lock(&conns_mu);
    for (dbconn_t *c = conns, *n; c; c = n) {
        n = c->next;
        conn_close(c, skip_checkpoint);
        pthread_mutex_destroy(&c->mu);
        free(c);
    }
    conns = NULL;
    pthread_mutex_unlock(&conns_mu);
    tl_conn = NULL;
    if (holder) {
        conn_close(holder, 0);
        free(holder);
        holder = NULL;
    }
    uninstall_sigbus();
    srv_memlru_free(front);
    srv_memlru_free(blob_mem);
    front = blob_mem = NULL;
    free(touch_keys);
    free(touch_kind);
    touch_keys = NULL;
    touch_kind = NULL;
    mode = MODE_OFF;
}

/* ---- rows ---- */

static void row_sum(const char *key, const void *data, size_t len, unsigned char out[32])
{
    srv_sha256_t s;
    srv_sha256_init(&s);
    srv_sha256_update(&s, key, strlen(key));
    srv_sha256_update(&s, "\n", 1);
    srv_sha256_update(&s, data, len);
    srv_sha256_final(&s, out);
}

static int sql_get(int kind, const char *key, void **data, size_t *len)
{
    dbconn_t *c = conn_acquire();
    if (!c)
        return 0;
    sqlite3_busy_timeout(c->db, LOOKUP_BUSY_MS);
    sqlite3_stmt *st = c->st[kind ? ST_BGET : ST_GET];
    sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
    int rc = sqlite3_step(st);
    int hit = 0;
    if (rc == SQLITE_ROW) {
        const void *b = sqlite3_column_blob(st, 0);
        int n = sqlite3_column_bytes(st, 0);
        const void *sum = sqlite3_column_blob(st, 1);
        int sum_len = sqlite3_column_bytes(st, 1);
        unsigned char want[32];
        row_sum(key, b, (size_t)n, want);
        if (sqlite3_column_type(st, 1) == SQLITE_NULL) {
            /* A row from before checksums: recomputed and overwritten. */
            if (!__atomic_exchange_n(&legacy_logged, 1, __ATOMIC_ACQ_REL))
                srv_log("info", "msg=\"cache rows without a checksum (older cache file) are recomputed\"");
        } else if (sum_len != 32 || memcmp(sum, want, 32) != 0) {
            srv_metrics_inc(SRV_CTR_CACHE_CHECKSUM_FAILURES);
            srv_log("warn", "msg=\"cache row failed its checksum; recomputing it\" table=%s key=%s",
                    kind ? "blobs" : "answers", key);
        } else {
            char *copy = malloc((size_t)n + 1);
            if (copy) {
                if (n)
                    memcpy(copy, b, (size_t)n);
                copy[n] = '\0';
                *data = copy;
                *len = (size_t)n;
                hit = 1;
            }
        }
    } else if (rc != SQLITE_DONE) {
        fail(c->db, rc, kind ? "blob-get" : "get");
    }
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    conn_release(c);
    if (hit)
        touch(key, kind);
    return hit;
}

/* Under an open write transaction: evict LRU rows until under the cap. */
static int evict(dbconn_t *c)
{
    for (int rounds = 0; rounds < 1000; rounds++) {
        sqlite3_stmt *st = c->st[ST_BYTES];
        double bytes = 0;
        int rc = sqlite3_step(st);
        if (rc == SQLITE_ROW)
            bytes = (double)sqlite3_column_int64(st, 0);
        sqlite3_reset(st);
        if (rc != SQLITE_ROW)
            return rc == SQLITE_DONE ? SQLITE_OK : rc;
        srv_metrics_set_gauge(SRV_GAUGE_CACHE_BYTES, (long)bytes);
        if (bytes <= cap_bytes)
            return SQLITE_OK;
        /* Collect a batch first: deleting while stepping the same query is not allowed. */
        char keys[32][65];
        int kinds[32], n = 0;
        double sizes[32];
        st = c->st[ST_OLDEST];
        while ((rc = sqlite3_step(st)) == SQLITE_ROW && n < 32) {
            kinds[n] = sqlite3_column_int(st, 0);
            snprintf(keys[n], sizeof keys[n], "%s", (const char *)sqlite3_column_text(st, 1));
            sizes[n] = (double)sqlite3_column_int64(st, 2);
            n++;
        }
        sqlite3_reset(st);
        if (rc != SQLITE_DONE && rc != SQLITE_ROW)
            return rc;
        if (n == 0)
            return SQLITE_OK;
        /* Only as many as the cap needs: the batch may reach the newest
         * rows, the one just stored among them. */
        for (int i = 0; i < n && bytes > cap_bytes; i++) {
            sqlite3_stmt *d = c->st[kinds[i] ? ST_DEL_BLOB : ST_DEL_ANSWER];
            sqlite3_bind_text(d, 1, keys[i], -1, SQLITE_TRANSIENT);
            rc = step_done(d);
            sqlite3_clear_bindings(d);
            if (rc != SQLITE_OK)
                return rc;
            bytes -= sizes[i];
            srv_metrics_inc(SRV_CTR_CACHE_EVICTIONS);
        }
    }
    return SQLITE_OK;
}

static void sql_put_counted(int kind, const char *key, const void *data, size_t len, int count);
static void sql_put(int kind, const char *key, const void *data, size_t len)
{
    sql_put_counted(kind, key, data, len, 1);
}

static void sql_put_counted(int kind, const char *key, const void *data, size_t len, int count)
{
    if ((double)len > cap_bytes)
        return;
    dbconn_t *c = conn_acquire();
    if (!c)
        return;
    unsigned char sum[32];
    row_sum(key, data, len, sum);
    sqlite3_busy_timeout(c->db, STORE_BUSY_MS);
    pthread_mutex_lock(&write_mu);
    int rc = step_done(c->st[ST_BEGIN]);
    if (rc != SQLITE_OK) {
        pthread_mutex_unlock(&write_mu);
        fail(c->db, rc, "begin");
        conn_release(c);
        return;
    }
    sqlite3_stmt *st = c->st[kind ? ST_BPUT : ST_PUT];
    sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
    sqlite3_bind_blob(st, 2, data, (int)len, SQLITE_STATIC);
    sqlite3_bind_int64(st, 3, (sqlite3_int64)len);
    sqlite3_bind_double(st, 4, srv_wall_time());
    sqlite3_bind_blob(st, 5, sum, 32, SQLITE_STATIC);
    rc = step_done(st);
    sqlite3_clear_bindings(st);
    if (rc == SQLITE_OK)
        rc = evict(c);
    if (rc == SQLITE_OK)
        rc = step_done(c->st[ST_COMMIT]);
    if (rc != SQLITE_OK)
        step_done(c->st[ST_ROLLBACK]);
    pthread_mutex_unlock(&write_mu);
    if (rc != SQLITE_OK)
        fail(c->db, rc, kind ? "blob-put" : "put");
    conn_release(c);
    /* Counted once committed (a write fault seen at release degraded it). */
    if (rc == SQLITE_OK && !kind && count && !broken())
        srv_metrics_inc(SRV_CTR_CACHE_STORES);
}

/* An answer the memory front does not hold: SQLite's copy, put into the
 * front (*stamp: its stamp there, 0 when not stored), or a miss. */
static int sql_hit(const char *key, char **body, size_t *len, uint64_t *stamp)
{
    void *d = NULL;
    *stamp = 0;
    if (sql_get(0, key, &d, len)) {
        *body = d;
        *stamp = srv_memlru_put(front, key, d, *len);
        srv_metrics_inc(SRV_CTR_CACHE_HITS);
        return 1;
    }
    srv_metrics_inc(SRV_CTR_CACHE_MISSES);
    return 0;
}

int srv_cache_get_shared(const char *key, uint64_t known, const char **body, size_t *len,
                         uint64_t *stamp, srv_cache_view_t **view)
{
    *view = NULL;
    int got = srv_memlru_get_view(front, key, known, body, len, stamp, view);
    if (got) {
        srv_metrics_inc(SRV_CTR_CACHE_HITS);
        srv_metrics_inc(SRV_CTR_FRONT_HITS);
        touch(key, 0);
        return got;
    }
    char *copy = NULL;
    got = sql_hit(key, &copy, len, stamp);
    *body = copy;
    return got;
}

void srv_cache_view_release(srv_cache_view_t *v) { srv_memlru_view_release(v); }

int srv_cache_get(const char *key, char **body, size_t *len)
{
    const char *found = NULL;
    uint64_t stamp;
    srv_cache_view_t *view = NULL;
    if (!srv_cache_get_shared(key, 0, &found, len, &stamp, &view))
        return 0;
    if (!view) { /* SQLite's copy is the caller's */
        *body = (char *)found;
        return 1;
    }
    char *copy = malloc(*len + 1);
    if (copy)
        memcpy(copy, found, *len + 1);
    srv_cache_view_release(view);
    *body = copy;
    return copy != NULL;
}

void srv_cache_put(const char *key, const char *body, size_t len)
{
    if (mode == MODE_OFF)
        return;
    srv_memlru_put(front, key, body, len);
    sql_put(0, key, body, len);
}

/* A variant's row: an answer row under the SHA-256 of "key\nvariant", so it
 * is evicted, checksummed and touched like any answer. */
static void variant_key(const char *key, const char *variant, char out[65])
{
    char text[160];
    int n = snprintf(text, sizeof text, "%s\n%s", key, variant);
    srv_sha256_hex(text, n > 0 && (size_t)n < sizeof text ? (size_t)n : 0, out);
}

int srv_cache_get_variant(const char *key, const char *variant, const char **body, size_t *len,
                          srv_cache_view_t **view)
{
    *view = NULL;
    if (mode == MODE_OFF)
        return 0;
    char vk[65];
    variant_key(key, variant, vk);
    void *d = NULL;
    uint64_t stamp;
    if (srv_memlru_get_view(front, vk, 0, body, len, &stamp, view)) {
        touch(vk, 0);
        return 1;
    }
    if (sql_get(0, vk, &d, len)) {
        *body = d;
        srv_memlru_put(front, vk, d, *len);
        return 1;
    }
    return 0;
}

void srv_cache_put_variant(const char *key, const char *variant, const char *body, size_t len)
{
    if (mode == MODE_OFF)
        return;
    char vk[65];
    variant_key(key, variant, vk);
    srv_memlru_put(front, vk, body, len);
    sql_put_counted(0, vk, body, len, 0);
}

const char *srv_cache_mode(void)
{
    return mode == MODE_FILE ? "file" : mode == MODE_MEMORY ? "memory" : "off";
}

const char *srv_cache_state(void)
{
    if (mode == MODE_OFF)
        return "off";
    return broken() ? "degraded" : "ok";
}

double srv_cache_retry_in(char *reason, size_t reason_len)
{
    if (reason_len)
        reason[0] = '\0';
    if (mode == MODE_OFF || !broken())
        return -1;
    pthread_mutex_lock(&state_mu);
    double left = retry_at - srv_mono_time();
    if (reason_len)
        snprintf(reason, reason_len, "%s", degrade_reason);
    pthread_mutex_unlock(&state_mu);
    return left > 0 ? left : 0;
}

void *srv_blob_store(void) { return blob_mem; }

int srv_blob_get(void *store, const char *key, void **data, size_t *len)
{
    (void)store;
    char hk[65];
    srv_memlru_t *m = blob_mem;
    if (srv_memlru_get(m, key, data, len)) {
        srv_metrics_inc(SRV_CTR_BLOB_HITS);
        return 1;
    }
    /* Blob keys are the caller's strings; SQLite keys are their hashes. */
    srv_sha256_hex(key, strlen(key), hk);
    if (sql_get(1, hk, data, len)) {
        srv_memlru_put(m, key, *data, *len);
        srv_metrics_inc(SRV_CTR_BLOB_HITS);
        return 1;
    }
    srv_metrics_inc(SRV_CTR_BLOB_MISSES);
    return 0;
}

void srv_blob_put(void *store, const char *key, const void *data, size_t len)
{
    (void)store;
    char hk[65];
    srv_memlru_put(blob_mem, key, data, len);
    srv_sha256_hex(key, strlen(key), hk);
    sql_put(1, hk, data, len);
}
