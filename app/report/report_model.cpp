#include "app/report/report_model.hpp"
#include "orchestrator/spec/spec.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "app/report/report_format.hpp"
#include "orchestrator/views/fit_points.hpp"
#include "orchestrator/views/measured_cf.hpp"

namespace wetsweep::app::report {

using nlohmann::json;

double rel_half_width(const PointRow& p) {
    if (!(finite(p.F_ex) && finite(p.lo) && finite(p.hi) && p.F_ex > 0))
        return std::numeric_limits<double>::quiet_NaN();
    return (p.hi - p.lo) / 2 / p.F_ex;
}
bool bracketed_interval(const PointRow& p) {
    return p.bracketed && finite(p.F_ex) && finite(p.lo) && finite(p.hi) && p.lo > 0;
}

std::string point_params(const PointRow& p) {
    return "L = " + significant(p.L, 6) + ", h = " + significant(p.h, 6) + ", E_cb = " + significant(p.E_cb, 6) +
           ", s_cb = " + significant(p.s_cb, 6);
}
std::string point_name(const PointRow& p) { return "point " + std::to_string(p.id) + " (" + point_params(p) + ")"; }

namespace {

double requested_tolerance(const PointRow& p) {
    try {
        const json pj = parse_stored_json(p.point_json);
        if (pj.contains("estimator") && pj["estimator"].contains("tolerance") &&
            pj["estimator"]["tolerance"].is_number())
            return pj["estimator"]["tolerance"].get<double>();
    } catch (const std::exception&) {
    }
    return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

ReportData load_report(Store& store, const std::vector<std::int64_t>& ids) {
    ReportData rep;
    store.transaction([&] {
        for (const std::int64_t id : ids) {
            auto s = store.study(id);
            if (!s) {
                std::string known;
                for (const StudyRow& k : store.studies()) known += (known.empty() ? "" : ", ") + std::to_string(k.id);
                throw ReportInputError("no study " + std::to_string(id) + " in " + store.path() +
                                       (known.empty() ? " (it holds no studies)" : " (its studies: " + known + ")"));
            }
            StudyInfo si;
            si.row = *s;
            for (PointRow& p : store.points(id)) {
                if (rep.point_index.count(p.id)) continue;  // cannot happen: a point has one study
                PointInfo pi;
                pi.row = p;
                pi.study_id = id;
                pi.runs = store.point_runs(p.id);
                std::sort(pi.runs.begin(), pi.runs.end(), [](const RunRow& a, const RunRow& b) { return a.id < b.id; });
                for (const RunRow& r : pi.runs) rep.runs.emplace(r.id, r);
                pi.tolerance = requested_tolerance(p);
                const MeasuredCf m = measured_C_f(pi.runs, p.F_ex);
                pi.C_f = m.C_f;
                pi.n_C_f = m.runs;
                rep.point_index[p.id] = rep.points.size();
                si.points.push_back(rep.points.size());
                rep.points.push_back(std::move(pi));
            }
            rep.studies.push_back(std::move(si));
        }
    });

    std::vector<PointRow> rows;
    std::vector<double> C_f;
    for (const PointInfo& pi : rep.points) {
        rows.push_back(pi.row);
        C_f.push_back(pi.C_f);
    }
    const FitSelection sel = select_fit_points(rows, C_f);
    for (std::size_t i = 0; i < rep.points.size(); ++i) {
        PointInfo& pi = rep.points[i];
        pi.fitted = sel.fitted[i];
        pi.same_as = sel.stands_for[i] != pi.row.id ? sel.stands_for[i] : 0;
    }
    rep.fits = fit_all(sel.points, FitOptions{});

    std::vector<double> Ls;
    for (const FitPoint& p : sel.points)
        if (finite(p.L) && p.L > 0) Ls.push_back(p.L);
    std::sort(Ls.begin(), Ls.end());
    Ls.erase(std::unique(Ls.begin(), Ls.end()), Ls.end());
    rep.n_L_values = static_cast<int>(Ls.size());
    if (rep.n_L_values >= 2) {
        // The largest L whose points fix the master model alone (every constant identified and
        // a degree of freedom left); larger sizes that cannot (a section's far end) are named.
        auto points_at = [&](double L) {
            std::vector<FitPoint> at;
            for (const FitPoint& p : sel.points)
                if (p.L == L) at.push_back(p);
            return at;
        };
        rep.largest_L = Ls.back();
        for (auto L = Ls.rbegin(); L != Ls.rend(); ++L) {
            const std::vector<FitPoint> at = points_at(*L);
            const Fit m = fit_master(at, FitOptions{});
            if (m.ok && m.dof >= 1) {
                rep.largest_L = *L;
                break;
            }
            rep.larger_L_too_few.emplace_back(*L, static_cast<int>(at.size()));
        }
        if (rep.larger_L_too_few.size() == Ls.size()) rep.larger_L_too_few.clear();  // none can: the largest, as it is
        const std::vector<FitPoint> at_largest = points_at(rep.largest_L);
        rep.fits_largest_L = fit_all(at_largest, FitOptions{});
        // Boxes that follow h one to one (the default H = 1.5 h) are one geometry, fitted as
        // one; a box holding several h, or an h in several boxes, makes each box its own.
        std::vector<double> Hs, hs;
        std::vector<std::pair<double, double>> h_in_H;
        bool box_known = true;
        for (const FitPoint& p : at_largest) {
            box_known = box_known && finite(p.H);
            Hs.push_back(p.H);
            hs.push_back(p.h);
            h_in_H.emplace_back(p.h, p.H);
        }
        auto distinct = [](auto& v) {
            std::sort(v.begin(), v.end());
            v.erase(std::unique(v.begin(), v.end()), v.end());
            return v.size();
        };
        const std::size_t n_H = distinct(Hs), n_h = distinct(hs), n_pairs = distinct(h_in_H);
        const bool box_follows_h = n_pairs == n_H && n_pairs == n_h;
        if (box_known && n_H >= 2 && !box_follows_h)
            for (const double H : Hs) {
                std::vector<FitPoint> in_box;
                for (const FitPoint& p : at_largest)
                    if (p.H == H) in_box.push_back(p);
                ReportData::BoxFit box;
                box.H = H;
                box.n_points = static_cast<int>(in_box.size());
                box.fits = fit_all(in_box, FitOptions{});
                const Fit* m = box.fits.find("master");
                box.enough = m && m->ok && m->dof >= 1;
                rep.largest_L_by_box.push_back(std::move(box));
            }
    }
    return rep;
}

}  // namespace wetsweep::app::report
