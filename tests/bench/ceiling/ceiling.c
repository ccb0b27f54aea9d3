/* ceiling: the benchmark's reference server, the least work libmicrohttpd
 * can do per request: one constant JSON body in a persistent response object,
 * queued for every request, with the same threading model as gaitd (epoll
 * thread pool).  A request body (a POST) is read and dropped, as gaitd reads
 * one before it answers.  `make bench` runs wrk against it and against
 * gaitd's cached answers (GET /v1/models, cache hits of POST
 * /v1/displacement) in the same run and prints the ratios; each extra
 * "Name: value" argument is a header of every answer, so the ceiling sends
 * the bytes gaitd sends (Content-Type, ETag, X-Cache, X-Request-Id).
 * Usage: ceiling PORT [THREADS] [BODY_FILE] ["Name: value"]...
 * (PORT 0: any; prints port=N) */
#include <microhttpd.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static struct MHD_Response *resp;

static enum MHD_Result handler(void *cls, struct MHD_Connection *c, const char *url,
                               const char *method, const char *version, const char *upload,
                               size_t *upload_size, void **con_cls)
{
    (void)cls; (void)url; (void)method; (void)version; (void)upload;
    /* Answer on the second call, as gaitd does: a response queued on the
     * first call makes libmicrohttpd 0.9.75 close the connection. */
    static int marker;
    if (!*con_cls) {
        *con_cls = &marker;
        return MHD_YES;
    }
    if (*upload_size) {
        *upload_size = 0;     /* the body: read, not kept */
        return MHD_YES;
    }
    return MHD_queue_response(c, MHD_HTTP_OK, resp);
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        fprintf(stderr, "usage: ceiling PORT [THREADS] [BODY_FILE] [\"Name: value\"]...\n");
        return 2;
    }
    int port = atoi(argv[1]);
    unsigned threads = argc > 2 ? (unsigned)atoi(argv[2]) : 2;
    static char body[1 << 20] = "{\"ok\":true}";
    size_t len = strlen(body);
    if (argc > 3) {
        FILE *f = fopen(argv[3], "rb");
        if (!f) {
            perror(argv[3]);
            return 1;
        }
        len = fread(body, 1, sizeof body, f);
        fclose(f);
    }
    resp = MHD_create_response_from_buffer(len, body, MHD_RESPMEM_PERSISTENT);
    MHD_add_response_header(resp, "Content-Type", "application/json");
    for (int i = 4; i < argc; i++) {
        char name[128];
        const char *colon = strchr(argv[i], ':');
        if (!colon || colon == argv[i] || (size_t)(colon - argv[i]) >= sizeof name) {
            fprintf(stderr, "ceiling: a header is \"Name: value\" (got %s)\n", argv[i]);
            return 2;
        }
        memcpy(name, argv[i], (size_t)(colon - argv[i]));
        name[colon - argv[i]] = '\0';
        const char *value = colon + 1;
        while (*value == ' ')
            value++;
        MHD_add_response_header(resp, name, value);
    }
    sigset_t s;
    sigemptyset(&s);
    sigaddset(&s, SIGTERM);
    sigaddset(&s, SIGINT);
    pthread_sigmask(SIG_BLOCK, &s, NULL);
    struct MHD_Daemon *d = MHD_start_daemon(
        MHD_USE_INTERNAL_POLLING_THREAD | MHD_USE_EPOLL | MHD_USE_TURBO | MHD_USE_ITC,
        (uint16_t)port, NULL, NULL, handler, NULL, MHD_OPTION_THREAD_POOL_SIZE, threads,
        MHD_OPTION_CONNECTION_LIMIT, (unsigned)4096, MHD_OPTION_LISTEN_BACKLOG_SIZE, (unsigned)1024,
        MHD_OPTION_END);
    if (!d) {
        fprintf(stderr, "ceiling: cannot listen on port %d\n", port);
        return 1;
    }
    const union MHD_DaemonInfo *info = MHD_get_daemon_info(d, MHD_DAEMON_INFO_BIND_PORT);
    printf("port=%d\n", info ? (int)info->port : port);
    fflush(stdout);
    int sig;
    sigwait(&s, &sig);
    MHD_stop_daemon(d);
    MHD_destroy_response(resp);
    return 0;
}
