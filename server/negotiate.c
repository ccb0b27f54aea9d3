/* negotiate: the Accept field's media ranges and q-values (see negotiate.h).
 *
 * Grammar (RFC 9110 12.5.1, 12.4.2): a comma-separated list of
 * type "/" subtype *( OWS ";" OWS parameter ), a parameter being
 * token "=" ( token / quoted-string ); the parameter named q is the weight,
 * "0" to "1" with up to three decimals.  Quoted strings may hold commas and
 * semicolons, so the list is split by a scanner, not by strchr.  Elements
 * that do not parse are skipped (a client's typo should not turn a JSON
 * answer into a 406); media-type parameters other than q only make a range
 * more specific, as the one table format served has no variants. */
#define _GNU_SOURCE
#include "negotiate.h"

#include <microhttpd.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "api.h"
#include "sha256.h"

/* For one representation: the specificity and weight of the most specific
 * range seen so far that matches it (specificity 0: none matched). */
typedef struct {
    const char *type, *subtype;
    int specificity;
    int q;                 /* weight in thousandths */
} offer_t;

typedef struct {
    offer_t offers[2];     /* application/json, text/csv */
    int n_offers;
    int n_ranges;          /* elements that parsed as media ranges */
} accept_t;

static int is_tchar(char ch)
{
    return (ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') ||
           (ch != '\0' && strchr("!#$%&'*+-.^_`|~", ch) != NULL);
}

static const char *skip_ows(const char *p)
{
    while (*p == ' ' || *p == '\t')
        p++;
    return p;
}

/* A qvalue: "0" ["." 0*3DIGIT] / "1" ["." 0*3("0")], in thousandths; -1 if malformed. */
static int parse_q(const char *v, size_t n)
{
    if (n == 0 || (v[0] != '0' && v[0] != '1'))
        return -1;
    int q = (v[0] - '0') * 1000;
    if (n == 1)
        return q;
    if (v[1] != '.' || n > 5)
        return -1;
    int scale = 100;
    for (size_t i = 2; i < n; i++, scale /= 10) {
        if (v[i] < '0' || v[i] > '9')
            return -1;
        q += (v[i] - '0') * scale;
    }
    return q > 1000 ? -1 : q;
}

/* Scans one list element from *pp (up to the next comma outside quotes) and
 * records it; *pp is left after that comma. */
static void scan_element(const char **pp, accept_t *a)
{
    const char *p = skip_ows(*pp);
    const char *type = p;
    while (is_tchar(*p))
        p++;
    size_t tl = (size_t)(p - type);
    int ok = tl > 0 && *p == '/';
    const char *sub = ok ? ++p : p;
    while (is_tchar(*p))
        p++;
    size_t sl = (size_t)(p - sub);
    ok = ok && sl > 0;
    int q = 1000, n_params = 0;
    /* parameters */
    for (;;) {
        p = skip_ows(p);
        if (*p != ';')
            break;
        p = skip_ows(p + 1);
        const char *name = p;
        while (is_tchar(*p))
            p++;
        size_t nl = (size_t)(p - name);
        if (*p != '=' || nl == 0) {
            ok = 0;
            break;
        }
        p++;
        const char *val = p;
        size_t vl;
        if (*p == '"') {
            p++;
            while (*p && *p != '"') {
                if (*p == '\\' && p[1])
                    p++;
                p++;
            }
            if (*p != '"') {
                ok = 0;
                break;
            }
            p++;
            vl = (size_t)(p - val);
        } else {
            while (is_tchar(*p))
                p++;
            vl = (size_t)(p - val);
        }
        if (nl == 1 && (name[0] == 'q' || name[0] == 'Q')) {
            q = parse_q(val, vl);
            if (q < 0)
                ok = 0;
            /* what follows q are accept-extensions, not media-type parameters */
            break;
        }
        n_params++;
    }
    /* skip to the end of the element (past anything left unparsed) */
    while (*p && *p != ',') {
        if (*p == '"') {
            ok = 0;
            p++;
            while (*p && *p != '"')
                p += (*p == '\\' && p[1]) ? 2 : 1;
            if (*p)
                p++;
            continue;
        }
        if (*p != ' ' && *p != '\t')
            ok = 0;
        p++;
    }
    *pp = *p == ',' ? p + 1 : p;
    if (!ok)
        return;
    int any_type = tl == 1 && type[0] == '*', any_sub = sl == 1 && sub[0] == '*';
    if (any_type && !any_sub)
        return; /* "*" "/" subtype is not a media range */
    a->n_ranges++;
    int spec = any_type ? 1 : any_sub ? 2 : 3 + n_params;
    for (int i = 0; i < a->n_offers; i++) {
        offer_t *o = &a->offers[i];
        int match = any_type || (strlen(o->type) == tl && strncasecmp(o->type, type, tl) == 0 &&
                                 (any_sub || (strlen(o->subtype) == sl &&
                                              strncasecmp(o->subtype, sub, sl) == 0)));
        if (match && spec > o->specificity) {
            o->specificity = spec;
            o->q = q;
        }
    }
}

static void scan_value(const char *v, accept_t *a)
{
    const char *p = v;
    while (*p)
        scan_element(&p, a);
}

static void offers_init(accept_t *a, int csv_offered)
{
    memset(a, 0, sizeof *a);
    a->offers[0] = (offer_t){"application", "json", 0, 0};
    a->offers[1] = (offer_t){"text", "csv", 0, 0};
    a->n_offers = csv_offered ? 2 : 1;
}

static srv_repr_t choose(const accept_t *a)
{
    if (a->n_ranges == 0)
        return SRV_REPR_JSON;
    int qj = a->offers[0].specificity ? a->offers[0].q : 0;
    int qc = a->n_offers > 1 && a->offers[1].specificity ? a->offers[1].q : 0;
    if (qj == 0 && qc == 0)
        return SRV_REPR_NONE;
    /* a tie keeps the default */
    return qc > qj ? SRV_REPR_CSV : SRV_REPR_JSON;
}

srv_repr_t srv_negotiate_accept(const char *accept, int csv_offered)
{
    accept_t a;
    offers_init(&a, csv_offered);
    if (accept)
        scan_value(accept, &a);
    return choose(&a);
}

int srv_negotiate_has_csv(const api_endpoint_t *ep)
{
    return ep && ep->csv;
}

static enum MHD_Result accept_line(void *cls, enum MHD_ValueKind kind, const char *key,
                                   const char *value)
{
    (void)kind;
    if (key && value && strcasecmp(key, MHD_HTTP_HEADER_ACCEPT) == 0)
        scan_value(value, cls);
    return MHD_YES;
}

srv_repr_t srv_negotiate(struct MHD_Connection *c, const api_endpoint_t *ep)
{
    accept_t a;
    offers_init(&a, srv_negotiate_has_csv(ep));
    MHD_get_connection_values(c, MHD_HEADER_KIND, accept_line, &a);
    return choose(&a);
}

const char *srv_negotiate_offered(const api_endpoint_t *ep)
{
    return srv_negotiate_has_csv(ep) ? "application/json or text/csv" : "application/json";
}

void srv_negotiate_csv_etag(const char *json_etag, char out[68])
{
    srv_sha256_t s;
    srv_sha256_init(&s);
    static const char repr[] = "text/csv; header=present\n";
    srv_sha256_update(&s, repr, sizeof repr - 1);
    srv_sha256_update(&s, json_etag, strlen(json_etag));
    unsigned char d[32];
    srv_sha256_final(&s, d);
    out[0] = '"';
    for (int i = 0; i < 32; i++)
        snprintf(out + 1 + 2 * i, 3, "%02x", d[i]);
    out[65] = '"';
    out[66] = '\0';
}
