/* cache: SQLite answer cache and blob store behind in-memory LRUs (see cache.h). */
#include "cache.h"

#include <errno.h>
#include <pthread.h>
#include <sqlite3.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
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
    [ST_GET] = "SELECT body FROM answers WHERE key = ?1",
    [ST_PUT] = "INSERT INTO answers(key, body, size, atime) VALUES(?1, ?2, ?3, ?4) "
               "ON CONFLICT(key) DO UPDATE SET atime = excluded.atime",
    [ST_BYTES] = "SELECT value FROM meta WHERE name = 'bytes'",
    /* The least recently used rows of both tables, oldest first. */
    [ST_OLDEST] = "SELECT t, key, size FROM (SELECT 0 AS t, key, size, atime FROM answers"
                  " UNION ALL SELECT 1 AS t, key, size, atime FROM blobs) ORDER BY atime LIMIT 32",
    [ST_DEL_ANSWER] = "DELETE FROM answers WHERE key = ?1",
    [ST_DEL_BLOB] = "DELETE FROM blobs WHERE key = ?1",
    [ST_TOUCH] = "UPDATE answers SET atime = ?2 WHERE key = ?1 AND atime < ?2",
    [ST_TOUCH_BLOB] = "UPDATE blobs SET atime = ?2 WHERE key = ?1 AND atime < ?2",
    [ST_BGET] = "SELECT data FROM blobs WHERE key = ?1",
    [ST_BPUT] = "INSERT INTO blobs(key, data, size, atime) VALUES(?1, ?2, ?3, ?4) "
                "ON CONFLICT(key) DO UPDATE SET data = excluded.data, size = excluded.size, "
                "atime = excluded.atime",
    [ST_BEGIN] = "BEGIN IMMEDIATE",
    [ST_COMMIT] = "COMMIT",
    [ST_ROLLBACK] = "ROLLBACK",
};

static const char *const schema_sql =
    "CREATE TABLE IF NOT EXISTS answers(key TEXT PRIMARY KEY, body BLOB NOT NULL,"
    " size INTEGER NOT NULL, atime REAL NOT NULL);"
    "CREATE INDEX IF NOT EXISTS answers_atime ON answers(atime);"
    "CREATE TABLE IF NOT EXISTS blobs(key TEXT PRIMARY KEY, data BLOB NOT NULL,"
    " size INTEGER NOT NULL, atime REAL NOT NULL);"
    "CREATE INDEX IF NOT EXISTS blobs_atime ON blobs(atime);"
    "CREATE TABLE IF NOT EXISTS meta(name TEXT PRIMARY KEY, value INTEGER NOT NULL);"
    "INSERT OR IGNORE INTO meta(name, value) VALUES('bytes', 0);"
    "CREATE TRIGGER IF NOT EXISTS answers_ins AFTER INSERT ON answers BEGIN"
    " UPDATE meta SET value = value + NEW.size WHERE name = 'bytes'; END;"
    "CREATE TRIGGER IF NOT EXISTS answers_del AFTER DELETE ON answers BEGIN"
    " UPDATE meta SET value = value - OLD.size WHERE name = 'bytes'; END;"
    "CREATE TRIGGER IF NOT EXISTS blobs_ins AFTER INSERT ON blobs BEGIN"
    " UPDATE meta SET value = value + NEW.size WHERE name = 'bytes'; END;"
    "CREATE TRIGGER IF NOT EXISTS blobs_del AFTER DELETE ON blobs BEGIN"
    " UPDATE meta SET value = value - OLD.size WHERE name = 'bytes'; END;"
    "CREATE TRIGGER IF NOT EXISTS blobs_upd AFTER UPDATE OF size ON blobs BEGIN"
    " UPDATE meta SET value = value + NEW.size - OLD.size WHERE name = 'bytes'; END;";

typedef struct dbconn {
    sqlite3 *db;
    sqlite3_stmt *st[ST_N];
    int gen;
    struct dbconn *next;
} dbconn_t;

typedef enum { MODE_OFF = 0, MODE_FILE, MODE_MEMORY } mode_t_;

static mode_t_ mode;
static char uri[1200];
static char file_path[1024];
static int open_flags;
static double cap_bytes;
static int sql_broken;                 /* atomic: SQLite given up */
static int sql_gen;                    /* atomic: bumped to make threads reopen */
static int busy_logged;
static pthread_mutex_t conns_mu = PTHREAD_MUTEX_INITIALIZER;
static dbconn_t *conns;                /* every connection, for closing */
static __thread dbconn_t *tl_conn;
static dbconn_t *holder;               /* keeps a :memory: database alive */
static srv_memlru_t *front, *blob_mem;
static ino_t file_ino;
static dev_t file_dev;

/* Touched keys waiting for an access-time update (kind 0 answer, 1 blob). */
#define TOUCH_CAP 4096
static pthread_mutex_t touch_mu = PTHREAD_MUTEX_INITIALIZER;
static char (*touch_keys)[65];
static unsigned char *touch_kind;
static size_t n_touch;
static pthread_t maint_thread;
static int maint_started, maint_stop;
static pthread_mutex_t maint_mu = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t maint_cv = PTHREAD_COND_INITIALIZER;

/* A lookup runs on an HTTP thread: wait for a lock only briefly (a miss
 * costs a computation, a long wait blocks every request on that thread).
 * A worker stores before it answers, so its wait is bounded too. */
#define LOOKUP_BUSY_MS 100
#define STORE_BUSY_MS 500

static int broken(void) { return __atomic_load_n(&sql_broken, __ATOMIC_ACQUIRE); }

/* Give up on SQLite for the rest of the run (once, logged, counted). */
static void degrade(sqlite3 *db, int rc, const char *what)
{
    srv_metrics_inc(SRV_CTR_CACHE_ERRORS);
    int expected = 0;
    if (__atomic_compare_exchange_n(&sql_broken, &expected, 1, 0, __ATOMIC_ACQ_REL, __ATOMIC_ACQUIRE)) {
        srv_metrics_set_gauge(SRV_GAUGE_CACHE_DEGRADED, 1);
        srv_log("error", "msg=\"cache disabled, computing without it\" op=%s sqlite=\"%s\" detail=\"%s\"",
                what, sqlite3_errstr(rc), db ? sqlite3_errmsg(db) : "");
    }
}

/* A transient failure (busy/locked past busy_timeout): skip this operation only. */
static void transient(sqlite3 *db, int rc, const char *what)
{
    srv_metrics_inc(SRV_CTR_CACHE_ERRORS);
    if (!__atomic_exchange_n(&busy_logged, 1, __ATOMIC_ACQ_REL))
        srv_log("warn", "msg=\"cache busy, skipping it for this request (logged once)\" op=%s sqlite=\"%s\"",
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

static int exec_schema(sqlite3 *db);

static void conn_close(dbconn_t *c)
{
    for (int i = 0; i < ST_N; i++)
        sqlite3_finalize(c->st[i]);
    memset(c->st, 0, sizeof c->st);
    if (c->db)
        sqlite3_close_v2(c->db);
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

static int conn_open(dbconn_t *c)
{
    int rc = sqlite3_open_v2(uri, &c->db, open_flags, NULL);
    if (rc != SQLITE_OK) {
        fail(c->db, rc, "open");
        conn_close(c);
        return -1;
    }
    sqlite3_extended_result_codes(c->db, 1);
    sqlite3_busy_timeout(c->db, LOOKUP_BUSY_MS);
    rc = prepare_all(c);
    if ((rc & 0xff) == SQLITE_ERROR) {
        /* No tables: a file deleted while running and recreated empty by
         * this open.  Create the schema, then prepare again. */
        sqlite3_busy_timeout(c->db, STORE_BUSY_MS);
        rc = exec_schema(c->db);
        if (rc == SQLITE_OK)
            rc = prepare_all(c);
    }
    if (rc != SQLITE_OK) {
        fail(c->db, rc, "prepare");
        conn_close(c);
        return -1;
    }
    c->gen = __atomic_load_n(&sql_gen, __ATOMIC_ACQUIRE);
    return 0;
}

/* This thread's connection, (re)opened as needed; NULL when SQLite is off. */
static dbconn_t *conn_get(void)
{
    if (mode == MODE_OFF || broken())
        return NULL;
    dbconn_t *c = tl_conn;
    if (c && c->gen != __atomic_load_n(&sql_gen, __ATOMIC_ACQUIRE))
        conn_close(c);
    if (c && c->db)
        return c;
    if (!c) {
        c = calloc(1, sizeof *c);
        if (!c)
            return NULL;
        pthread_mutex_lock(&conns_mu);
        c->next = conns;
        conns = c;
        pthread_mutex_unlock(&conns_mu);
        tl_conn = c;
    }
    if (conn_open(c) != 0)
        return NULL;
    return c;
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

/* Set up the schema through a fresh connection (also the :memory: holder). */
static int setup_db(void)
{
    dbconn_t *c = calloc(1, sizeof *c);
    if (!c)
        return -1;
    int rc = sqlite3_open_v2(uri, &c->db, open_flags, NULL);
    if (rc == SQLITE_OK) {
        sqlite3_extended_result_codes(c->db, 1);
        sqlite3_busy_timeout(c->db, 5000);
        rc = exec_schema(c->db);
    }
    if (rc != SQLITE_OK) {
        degrade(c->db, rc, "schema");
        conn_close(c);
        free(c);
        return -1;
    }
    remember_inode();
    if (mode == MODE_MEMORY) {
        holder = c;
    } else {
        conn_close(c);
        free(c);
    }
    return 0;
}

static void touch(const char *key, int kind)
{
    if (mode == MODE_OFF || broken())
        return;
    pthread_mutex_lock(&touch_mu);
    if (n_touch < TOUCH_CAP) {
        memcpy(touch_keys[n_touch], key, 64);
        touch_keys[n_touch][64] = '\0';
        touch_kind[n_touch] = (unsigned char)kind;
        n_touch++;
    }
    pthread_mutex_unlock(&touch_mu);
}

static int step_done(sqlite3_stmt *st)
{
    int rc = sqlite3_step(st);
    sqlite3_reset(st);
    return rc == SQLITE_DONE || rc == SQLITE_ROW ? SQLITE_OK : rc;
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
    pthread_mutex_unlock(&touch_mu);
    if (!n)
        return;
    dbconn_t *c = conn_get();
    if (!c)
        return;
    sqlite3_busy_timeout(c->db, STORE_BUSY_MS);
    double now = srv_wall_time();
    int rc = step_done(c->st[ST_BEGIN]);
    if (rc != SQLITE_OK) {
        fail(c->db, rc, "touch-begin");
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
    if (rc != SQLITE_OK) {
        step_done(c->st[ST_ROLLBACK]);
        fail(c->db, rc, "touch");
    }
}

static void check_file(void)
{
    if (mode != MODE_FILE || broken())
        return;
    struct stat st;
    if (stat(file_path, &st) == 0 && st.st_ino == file_ino && st.st_dev == file_dev)
        return;
    srv_metrics_inc(SRV_CTR_CACHE_ERRORS);
    srv_log("warn", "msg=\"cache file vanished or was replaced; reopening it\" path=\"%s\"", file_path);
    /* Schema first, then the generation bump: a thread that reopened
     * in between would find a file without tables. */
    if (setup_db() != 0)
        return;
    __atomic_fetch_add(&sql_gen, 1, __ATOMIC_ACQ_REL);
    srv_log("info", "msg=\"cache reopened\" path=\"%s\"", file_path);
}

static void update_bytes_gauge(void)
{
    dbconn_t *c = conn_get();
    if (!c)
        return;
    sqlite3_stmt *st = c->st[ST_BYTES];
    if (sqlite3_step(st) == SQLITE_ROW)
        srv_metrics_set_gauge(SRV_GAUGE_CACHE_BYTES, (long)sqlite3_column_int64(st, 0));
    sqlite3_reset(st);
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
        pthread_cond_timedwait(&maint_cv, &maint_mu, &ts);
        pthread_mutex_unlock(&maint_mu);
        check_file();
        flush_touches();
        update_bytes_gauge();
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
        snprintf(uri, sizeof uri, "%s", cfg->cache);
        open_flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
    }
    if (setup_db() == 0)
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
    pthread_mutex_lock(&conns_mu);
    for (dbconn_t *c = conns, *n; c; c = n) {
        n = c->next;
        conn_close(c);
        free(c);
    }
    conns = NULL;
    pthread_mutex_unlock(&conns_mu);
    tl_conn = NULL;
    if (holder) {
        conn_close(holder);
        free(holder);
        holder = NULL;
    }
    srv_memlru_free(front);
    srv_memlru_free(blob_mem);
    front = blob_mem = NULL;
    free(touch_keys);
    free(touch_kind);
    touch_keys = NULL;
    touch_kind = NULL;
    mode = MODE_OFF;
}

static int sql_get(int kind, const char *key, void **data, size_t *len)
{
    dbconn_t *c = conn_get();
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
        char *copy = malloc((size_t)n + 1);
        if (copy) {
            if (n)
                memcpy(copy, b, (size_t)n);
            copy[n] = '\0';
            *data = copy;
            *len = (size_t)n;
            hit = 1;
        }
    } else if (rc != SQLITE_DONE) {
        fail(c->db, rc, kind ? "blob-get" : "get");
    }
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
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

static void sql_put(int kind, const char *key, const void *data, size_t len)
{
    dbconn_t *c = conn_get();
    if (!c)
        return;
    if ((double)len > cap_bytes)
        return;
    sqlite3_busy_timeout(c->db, STORE_BUSY_MS);
    int rc = step_done(c->st[ST_BEGIN]);
    if (rc != SQLITE_OK) {
        fail(c->db, rc, "begin");
        return;
    }
    sqlite3_stmt *st = c->st[kind ? ST_BPUT : ST_PUT];
    sqlite3_bind_text(st, 1, key, -1, SQLITE_STATIC);
    sqlite3_bind_blob(st, 2, data, (int)len, SQLITE_STATIC);
    sqlite3_bind_int64(st, 3, (sqlite3_int64)len);
    sqlite3_bind_double(st, 4, srv_wall_time());
    rc = step_done(st);
    sqlite3_clear_bindings(st);
    if (rc == SQLITE_OK)
        rc = evict(c);
    if (rc == SQLITE_OK)
        rc = step_done(c->st[ST_COMMIT]);
    if (rc != SQLITE_OK) {
        step_done(c->st[ST_ROLLBACK]);
        fail(c->db, rc, kind ? "blob-put" : "put");
        return;
    }
    if (!kind)
        srv_metrics_inc(SRV_CTR_CACHE_STORES);
}

int srv_cache_get(const char *key, char **body, size_t *len)
{
    void *d = NULL;
    if (srv_memlru_get(front, key, &d, len)) {
        *body = d;
        srv_metrics_inc(SRV_CTR_CACHE_HITS);
        srv_metrics_inc(SRV_CTR_FRONT_HITS);
        touch(key, 0);
        return 1;
    }
    if (sql_get(0, key, &d, len)) {
        *body = d;
        srv_memlru_put(front, key, d, *len);
        srv_metrics_inc(SRV_CTR_CACHE_HITS);
        return 1;
    }
    srv_metrics_inc(SRV_CTR_CACHE_MISSES);
    return 0;
}

void srv_cache_put(const char *key, const char *body, size_t len)
{
    if (mode == MODE_OFF)
        return;
    srv_memlru_put(front, key, body, len);
    if (broken())
        srv_metrics_inc(SRV_CTR_CACHE_STORES);
    else
        sql_put(0, key, body, len);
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
