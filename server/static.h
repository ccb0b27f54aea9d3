/* static: the dashboard (/dashboard/) and the interactive API docs (/docs/),
 * served from files embedded in the binary at build time
 * (scripts/embed_assets.sh: .incbin of each file under server/dashboard/ and
 * server/docs/ plus a gzip -n copy), so they work from any working directory
 * and fetch nothing from outside the daemon.
 *
 * GET / redirects to /dashboard/, /dashboard and /docs to their slash forms,
 * a directory path serves its index.html.  Every asset has a strong ETag
 * (If-None-Match gives 304), Cache-Control (no-cache for pages, a year for
 * the versioned files under vendor/) and Vary: Accept-Encoding; the gzip copy
 * is sent when the client accepts gzip and it is smaller. */
#ifndef SRV_STATIC_H
#define SRV_STATIC_H

#include <stddef.h>

struct MHD_Connection;
struct MHD_Response;

typedef struct {
    const char *path;                 /* URL path, e.g. "/dashboard/app.js"; NULL ends the table */
    const unsigned char *data;
    const unsigned long *len;
    const unsigned char *gz;
    const unsigned long *gz_len;
    const char *etag;                 /* quoted, of the identity representation */
    const char *gz_etag;              /* quoted, of the gzip representation */
} srv_asset_t;

/* The generated table (build/gen/static_table.c). */
extern const srv_asset_t srv_assets[];

/* The embedded asset at a URL path (after the index and no redirect), or NULL. */
const srv_asset_t *srv_static_find(const char *path);

/* The Content-Type for an asset path, chosen by its extension. */
const char *srv_static_content_type(const char *path);

/* Whether an Accept-Encoding value allows gzip (RFC 9110 12.5.3: "gzip" or
 * "*" with a q-value other than 0). */
int srv_static_accepts_gzip(const char *accept_encoding);

/* Answer a request for a static path.  Returns 0 when `path` is not one
 * (the caller goes on routing); otherwise the HTTP status, with *resp a new
 * response (the caller adds its common headers, queues and destroys it), or
 * *resp NULL when out of memory. */
int srv_static_answer(struct MHD_Connection *c, const char *method, const char *path,
                      struct MHD_Response **resp);

#endif
