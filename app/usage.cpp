#include "app/usage.hpp"

#include <cstdio>
#include <cstring>

namespace wetsweep::app {

namespace {
struct CommandText {
    const char* name;
    const char* summary;
    const char* usage;
};

const CommandText kCommands[] = {
    {"run", "one engine run from a scene file to a result file",
     "usage: wetsweep run SCENE.json --out RESULT.json [--checkpoint FILE [--checkpoint-every SECONDS]]\n"
     "                    [--resume FILE [--t-max T]] [--check-every N] [--judge [--no-early-stop]]\n"
     "  --out RESULT.json        where the result goes (written atomically)\n"
     "  --checkpoint FILE        save the engine's state there (every 60 s unless --checkpoint-every) and at the end\n"
     "  --checkpoint-every S     seconds between checkpoints\n"
     "  --resume FILE            go on from a checkpoint of the same scene (t_max may differ)\n"
     "  --t-max T                run to T instead of the scene's t_max (a continuation ends as a run made to T at once)\n"
     "  --check-every N          debug mode: check every invariant of the engine after each N events\n"
     "  --judge                  as the daemon runs it: stop as soon as the arrest criterion decides\n"
     "  --no-early-stop          with --judge: judge, but run to t_max\n"},
    {"threshold", "F_ex at one point from the command line",
     "usage: wetsweep threshold POINT.json --out RESULT.json [--jobs N]\n"
     "  POINT.json               a scene without F, plus tolerance, budget, F_guess, max_runs, method,\n"
     "                           cost_aware, early_stop\n"
     "  --out RESULT.json        where the estimate and every run go\n"
     "  --jobs N                 runs at once (1 to 256; default 1)\n"},
    {"serve", "the daemon: scheduler, HTTP API and web page",
     "usage: wetsweep serve [--db PATH] [--workers N] [--port P] [--host H --token T] [--web DIR]\n"
     "                      [--executor local|slurm] [--partition P] [--max-jobs K] [--poll-interval S]\n"
     "                      [--max-failures N] [--run-timeout S] [--checkpoint-every S] [--max-points N]\n"
     "                      [--import-payload-limit MIB]\n"
     "                      [--keep-checkpoints undecided|all|none]\n"
     "  --db PATH                the store (default wetsweep.db; created if absent)\n"
     "  --workers N              runs at once with the local executor (default: one per core)\n"
     "  --port P, --host H       where the API listens (default 127.0.0.1:8080; port 0: any free port)\n"
     "  --token T                required of every request (also WETSWEEP_TOKEN); needed off loopback\n"
     "  --web DIR                the built web page (default: the installed share/wetsweep/web beside the binary, else web/dist of the source tree)\n"
     "  --executor local|slurm   where runs go (default local)\n"
     "  --partition P, --max-jobs K, --poll-interval S   the Slurm executor's partition, jobs and poll period\n"
     "  --max-failures N         failed attempts before a run is given up (default 3)\n"
     "  --run-timeout S          seconds a run may take (default 0: no limit)\n"
     "  --checkpoint-every S     seconds between a run's checkpoints (default 30)\n"
     "  --max-points N           the largest grid a submission may have (default 1000)\n"
     "  --import-payload-limit MIB  the largest archive content POST /api/import decompresses\n"
     "                           (1 to 512, default 128)\n"
     "  --keep-checkpoints P     what a finished run keeps of its checkpoint: undecided (default: only undecided\n"
     "                           runs keep theirs, they may be continued), all, none (see wetsweep gc)\n"},
    {"submit", "store a study spec (the daemon picks it up)",
     "usage: wetsweep submit SPEC.json [--db PATH] [--max-points N] [--if-absent]\n"
     "  --db PATH                the store (default wetsweep.db)\n"
     "  --max-points N           the largest grid accepted (default 1000)\n"
     "  --if-absent              submit only when no study of the spec's name is stored; else say which one is\n"},
    {"status", "the studies, or one study's points",
     "usage: wetsweep status [ID] [--db PATH] [--json | --watch [--interval S]]\n"
     "  ID                       one study and its points (default: the list of studies)\n"
     "  --db PATH                the store (default wetsweep.db)\n"
     "  --json                   what the API answers (GET /api/studies, GET /api/studies/{id} with points)\n"
     "  --watch                  a live progress line (the study, or every active one): points, runs finished of\n"
     "                           those expected, CPU time to go; ends when they are finished, or with Ctrl-C\n"
     "  --interval S             seconds between two lines of --watch (default 2)\n"},
    {"cancel", "cancel a study",
     "usage: wetsweep cancel ID [--db PATH]\n"
     "  --db PATH                the store (default wetsweep.db)\n"},
    {"priority", "change a queued or running study's priority (its share of the workers)",
     "usage: wetsweep priority ID N [--db PATH]\n"
     "  N                        the new priority, an integer from 1 to 100 (as the spec's); the daemon\n"
     "                           uses it from its next pick (PATCH /api/studies/{id} does the same)\n"
     "  --db PATH                the store (default wetsweep.db)\n"},
    {"retry", "give a study's failed runs and points another go (after what made them fail is mended)",
     "usage: wetsweep retry ID [--db PATH]\n"
     "  ID                       a queued, running, complete or failed study (a canceled one stays canceled)\n"
     "                           its failed runs go back to the queue with their failure count reset, its failed\n"
     "                           points run again; a running daemon picks them up (POST /api/studies/{id}/retry)\n"
     "  --db PATH                the store (default wetsweep.db)\n"},
    {"export", "a study's points or runs as CSV on stdout, or studies as an archive file",
     "usage: wetsweep export ID --csv [--points|--runs] [--db PATH]\n"
     "       wetsweep export --archive FILE [--after BASE]... [ID...] [--db PATH]\n"
     "  --csv                    CSV on stdout\n"
     "  --points, --runs         one line per point (default), or per run of each point\n"
     "  --archive FILE           a compressed, checksummed archive of the studies (all when no ID),\n"
     "                           their points and finished runs with results and series (no checkpoints)\n"
     "  --after BASE             a continuation of the archive BASE (repeatable): the finished runs BASE\n"
     "                           holds as they are travel as their keys only; import BASE before FILE\n"
     "  --db PATH                the store (default wetsweep.db)\n"},
    {"import", "merge archives made by export --archive into a store",
     "usage: wetsweep import FILE... [--db PATH] [--checkpoints-from DIR]\n"
     "  FILE...                  archives, imported in the order given (a base before its continuations), one\n"
     "                           line of counts each; every file is checked before the store is opened. Runs\n"
     "                           already in the store are matched by run key, never duplicated\n"
     "  --db PATH                the store (default wetsweep.db; created if absent)\n"
     "  --checkpoints-from DIR   the run directories of the store the archive was made from (e.g. OLD.db.runs):\n"
     "                           a queued or undecided run without a checkpoint takes a copy of the one of\n"
     "                           the same scene there, so it resumes instead of starting again from t = 0\n"
     "                           (after the last archive)\n"},
    {"gc", "reclaim the disk of finished runs: checkpoints no longer needed, temporary leftovers",
     "usage: wetsweep gc [--db PATH] [--keep-checkpoints undecided|all|none] [--dry-run] [--verbose]\n"
     "  --db PATH                the store (default wetsweep.db); it is only read: no result or series is deleted\n"
     "  --keep-checkpoints P     the checkpoints of finished runs to keep: undecided (default: those that may be\n"
     "                           continued), all, none; *.tmp leftovers of finished runs always go\n"
     "  --dry-run                say what would be freed, remove nothing\n"
     "  --verbose                one line per file\n"},
    {"judge", "recorded runs judged again by this binary's arrest rules (nothing is written)",
     "usage: wetsweep judge RESULT.json... | --db PATH  [--theta-safe X]\n"
     "  RESULT.json...           result files of `wetsweep run --judge` or of a daemon's run directories\n"
     "  --db PATH                every done run of a store (read only) whose series carries the criteria's\n"
     "                           columns (runs stored before 2026-12-24 do not: they are named on stderr)\n"
     "  --theta-safe X           both rules' fold margin for a flowing call before t_max (2E_x/(N E_cb) >= X;\n"
     "                           default 1.1): what an early call would have said with another margin\n"
     "  One JSON object per line: the scene, the verdicts stored with the run and the rules' verdicts now,\n"
     "  replayed sample by sample and stopped where the run would have stopped. A rule that would decide\n"
     "  only after the run's last sample is undecided: a replay sees no further than the run went.\n"
     "  Exit 1 when some run could not be read.\n"},
    {"report", "a self-contained report (Markdown, plots, CSVs) of studies",
     "usage: wetsweep report ID... --out DIR [--db PATH]\n"
     "  ID...                    the studies to report on, together\n"
     "  --out DIR                where report.md and its files go\n"
     "  --db PATH                the store (default wetsweep.db)\n"},
    {"bench", "the engine's speed on fixed scenes, as JSON",
     "usage: wetsweep bench [--only SCENE] [--events N] [--nl-skin X] [--list-frame fixed|flow] [--cache DIR]\n"
     "  --only SCENE             one scene (default: all):\n"
     "                             reference      L = 20, F = 0, the hot start to t = 50 (mostly settled)\n"
     "                             hardspheres    5,000 hard spheres, phi = 0.43, periodic cube\n"
     "                             forced         the reference scene at F = 0.7 to t = 100\n"
     "                             large          L = 60, the hot start to t = 5 (memory: its former name)\n"
     "                             uniform        the reference scene under a uniform field F = 0.001\n"
     "                             flowing        L = 20, F = 0.85, spun up to t = 60, timed to t = 80\n"
     "                             settled_large  L = 50, F = 0, spun up to t = 40, timed to t = 50\n"
     "                             flowing_large  L = 50, F = 0.33, spun up to t = 40, timed to t = 44\n"
     "  --events N               events of the hard-sphere scene (default 5000000)\n"
     "  --nl-skin X              the neighbour lists' skin (default: each scene's own)\n"
     "  --list-frame MODE        fixed (default) or flow: list regions that move with the flow\n"
     "  --cache DIR              where spun-up states are kept (default state/bench)\n"},
};

const CommandText* find(const std::string& cmd) {
    for (const CommandText& c : kCommands)
        if (cmd == c.name) return &c;
    return nullptr;
}
}  // namespace

const char* command_summary(const std::string& cmd) {
    const CommandText* c = find(cmd);
    return c ? c->summary : nullptr;
}

const char* command_usage(const std::string& cmd) {
    const CommandText* c = find(cmd);
    return c ? c->usage : nullptr;
}

int usage_error(const std::string& cmd, const std::string& message) {
    std::fprintf(stderr, "error: %s\n", message.c_str());
    if (const char* u = command_usage(cmd)) std::fputs(u, stderr);
    return 2;
}

}  // namespace wetsweep::app
