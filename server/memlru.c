/* memlru: chained hash table plus a doubly linked recency list, one mutex.
 * Each value is a reference-counted block: the map holds one reference, a
 * view (srv_memlru_get_view) one more, so that a value being sent keeps its
 * bytes after the map has let it go. */
#include "memlru.h"

#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

struct srv_memlru_view {
    unsigned refs;                /* atomic */
    size_t len;
    unsigned char data[];         /* len bytes and a NUL */
};

static srv_memlru_view_t *value_new(const void *data, size_t len)
{
    srv_memlru_view_t *v = malloc(sizeof *v + len + 1);
    if (!v)
        return NULL;
    v->refs = 1;
    v->len = len;
    memcpy(v->data, data, len);
    v->data[len] = '\0';
    return v;
}

void srv_memlru_view_release(srv_memlru_view_t *v)
{
    if (v && __atomic_sub_fetch(&v->refs, 1, __ATOMIC_ACQ_REL) == 0)
        free(v);
}

typedef struct entry {
    struct entry *hnext;          /* hash chain */
    struct entry *prev, *next;    /* recency: head = most recent */
    uint64_t hash;
    uint64_t stamp;               /* unique per stored value (srv_memlru_get_stamped) */
    size_t len;
    char *key;
    srv_memlru_view_t *value;
} entry_t;

struct srv_memlru {
    pthread_mutex_t mu;
    entry_t **buckets;
    size_t n_buckets, count, bytes, cap;
    entry_t *head, *tail;
    /* The stamp of the head entry (0: empty), set under mu, read without
     * it: a caller holding the most recently used value finds it there
     * without the lock, and its hit changes no order. */
    uint64_t head_stamp;
};

/* 8 bytes a step (keys are 64 hex digits, or a request's text): a
 * multiply-xorshift mix, ample for picking a bucket. */
static uint64_t key_hash(const char *s)
{
    size_t n = strlen(s);
    uint64_t h = 0x9e3779b97f4a7c15ULL ^ n, w;
    for (; n >= 8; s += 8, n -= 8) {
        memcpy(&w, s, 8);
        h = (h ^ w) * 0xff51afd7ed558ccdULL;
        h ^= h >> 32;
    }
    w = 0;
    memcpy(&w, s, n);
    h = (h ^ w) * 0xc4ceb9fe1a85ec53ULL;
    return h ^ (h >> 29);
}

/* The last stamp given out (atomic), shared by every map. */
static uint64_t last_stamp;

static size_t cost(const entry_t *e) { return e->len + strlen(e->key) + 1 + sizeof *e; }

srv_memlru_t *srv_memlru_new(size_t cap_bytes)
{
    srv_memlru_t *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    m->n_buckets = 1024;
    m->buckets = calloc(m->n_buckets, sizeof *m->buckets);
    if (!m->buckets) {
        free(m);
        return NULL;
    }
    m->cap = cap_bytes;
    pthread_mutex_init(&m->mu, NULL);
    return m;
}

static void free_entry(entry_t *e)
{
    free(e->key);
    srv_memlru_view_release(e->value);
    free(e);
}

void srv_memlru_free(srv_memlru_t *m)
{
    if (!m)
        return;
    for (entry_t *e = m->head, *n; e; e = n) {
        n = e->next;
        free_entry(e);
    }
    free(m->buckets);
    pthread_mutex_destroy(&m->mu);
    free(m);
}

static void set_head(srv_memlru_t *m, entry_t *e)
{
    m->head = e;
    __atomic_store_n(&m->head_stamp, e ? e->stamp : 0, __ATOMIC_RELEASE);
}

static void unlink_lru(srv_memlru_t *m, entry_t *e)
{
    if (e->prev)
        e->prev->next = e->next;
    else
        set_head(m, e->next);
    if (e->next)
        e->next->prev = e->prev;
    else
        m->tail = e->prev;
    e->prev = e->next = NULL;
}

static void push_front(srv_memlru_t *m, entry_t *e)
{
    e->prev = NULL;
    e->next = m->head;
    if (m->head)
        m->head->prev = e;
    set_head(m, e);
    if (!m->tail)
        m->tail = e;
}

static entry_t **find_slot(srv_memlru_t *m, const char *key, uint64_t h)
{
    entry_t **p = &m->buckets[h % m->n_buckets];
    while (*p && ((*p)->hash != h || strcmp((*p)->key, key) != 0))
        p = &(*p)->hnext;
    return p;
}

static void remove_entry(srv_memlru_t *m, entry_t *e)
{
    entry_t **p = find_slot(m, e->key, e->hash);
    if (*p == e)
        *p = e->hnext;
    unlink_lru(m, e);
    m->count--;
    m->bytes -= cost(e);
    free_entry(e);
}

static void grow(srv_memlru_t *m)
{
    size_t nb = m->n_buckets * 2;
    entry_t **b = calloc(nb, sizeof *b);
    if (!b)
        return;
    for (size_t i = 0; i < m->n_buckets; i++)
        for (entry_t *e = m->buckets[i], *n; e; e = n) {
            n = e->hnext;
            e->hnext = b[e->hash % nb];
            b[e->hash % nb] = e;
        }
    free(m->buckets);
    m->buckets = b;
    m->n_buckets = nb;
}

/* The lookup of both gets: under mu, the entry moved to the front. */
static entry_t *lookup_locked(srv_memlru_t *m, const char *key)
{
    entry_t *e = *find_slot(m, key, key_hash(key));
    if (e && m->head != e) {
        unlink_lru(m, e);
        push_front(m, e);
    }
    return e;
}

int srv_memlru_get_view(srv_memlru_t *m, const char *key, uint64_t known, const char **data,
                        size_t *len, uint64_t *stamp, srv_memlru_view_t **view)
{
    if (!m || m->cap == 0)
        return 0;
    if (known && __atomic_load_n(&m->head_stamp, __ATOMIC_ACQUIRE) == known) {
        *stamp = known;
        return 2;
    }
    pthread_mutex_lock(&m->mu);
    entry_t *e = lookup_locked(m, key);
    int got = 0;
    if (e && known && e->stamp == known) {
        got = 2;
    } else if (e) {
        __atomic_add_fetch(&e->value->refs, 1, __ATOMIC_RELAXED);
        *view = e->value;
        *data = (const char *)e->value->data;
        *len = e->len;
        got = 1;
    }
    if (e)
        *stamp = e->stamp;
    pthread_mutex_unlock(&m->mu);
    return got;
}

int srv_memlru_get_stamped(srv_memlru_t *m, const char *key, uint64_t known, void **data,
                           size_t *len, uint64_t *stamp)
{
    const char *shared = NULL;
    srv_memlru_view_t *v = NULL;
    int got = srv_memlru_get_view(m, key, known, &shared, len, stamp, &v);
    if (got != 1)
        return got;
    /* The copy is made outside the lock: the view keeps the bytes. */
    unsigned char *copy = malloc(*len + 1);
    if (copy)
        memcpy(copy, shared, *len + 1);
    srv_memlru_view_release(v);
    if (!copy)
        return 0;
    *data = copy;
    return 1;
}

int srv_memlru_get(srv_memlru_t *m, const char *key, void **data, size_t *len)
{
    uint64_t stamp;
    return srv_memlru_get_stamped(m, key, 0, data, len, &stamp);
}

uint64_t srv_memlru_put(srv_memlru_t *m, const char *key, const void *data, size_t len)
{
    if (!m || m->cap == 0)
        return 0;
    entry_t *e = calloc(1, sizeof *e);
    if (!e)
        return 0;
    e->key = strdup(key);
    e->value = value_new(data, len);
    if (!e->key || !e->value) {
        free_entry(e);
        return 0;
    }
    e->len = len;
    e->hash = key_hash(key);
    if (cost(e) > m->cap) {
        free_entry(e);
        return 0;
    }
    e->stamp = __atomic_add_fetch(&last_stamp, 1, __ATOMIC_RELAXED);
    uint64_t stamp = e->stamp;
    pthread_mutex_lock(&m->mu);
    entry_t *old = *find_slot(m, key, e->hash);
    if (old)
        remove_entry(m, old);
    while (m->tail && m->bytes + cost(e) > m->cap)
        remove_entry(m, m->tail);
    entry_t **slot = find_slot(m, key, e->hash);
    e->hnext = NULL;
    *slot = e;
    push_front(m, e);
    m->count++;
    m->bytes += cost(e);
    if (m->count > m->n_buckets)
        grow(m);
    pthread_mutex_unlock(&m->mu);
    return stamp;
}

size_t srv_memlru_bytes(srv_memlru_t *m)
{
    if (!m)
        return 0;
    pthread_mutex_lock(&m->mu);
    size_t b = m->bytes;
    pthread_mutex_unlock(&m->mu);
    return b;
}

size_t srv_memlru_count(srv_memlru_t *m)
{
    if (!m)
        return 0;
    pthread_mutex_lock(&m->mu);
    size_t c = m->count;
    pthread_mutex_unlock(&m->mu);
    return c;
}
