//! `tethermc report DIR` on a small campaign: every section is there, every figure is a PNG
//! that decodes, nothing is fetched from elsewhere, and the numbers in its tables are those of
//! `tethermc query` on the same directory, formatted by `tethermc::report::number`.

#[path = "common/binary.rs"]
mod binary;

use binary::{formatted, ok, query_csv, run_campaign, tethermc, CRAWL_CAMPAIGN};
use tethermc::report::campaign::{CRAWL_SQL, FLAG_SQL, STATUS_SQL};
use tethermc::report::number;
use tethermc::report::plot::SIZE;
use tethermc::report::stats::spearman;

/// Deployments with slow and fast initial reel-out (slack) and dispersed masses (micro-g).
const CAMPAIGN: &str = r#"
name = "report-test"
scenario = "deployment"
cases = 16
seed = 11
[set]
settle_eps_m = 0.02   # looser than the design's 0.01 m: shown among the fixed values
[dispersions]
reel_speed_factor1 = { dist = "uniform", low = 0.85, high = 1.1 }
reel_speed_factor2 = { dist = "uniform", low = 0.95, high = 1.05 }
m3_kg = { dist = "normal", sd = 0.01, relative = true }
theta_i_deg = { dist = "normal", mean = 30, sd = 1 }
[sensor]
rate_hz = 1.0
eps_bias_m = { dist = "normal", mean = 0, sd = 0.001 }
[stationkeeping_lengths]
mode = "trimmed"
mass_estimate_error = { dist = "normal", sd = 0.001 }
[criteria]
microg_g = 1e-6   # the eps bias and mass errors would fail every case at 1e-8 g
[traces]
nominal = false
failed_max = 0
worst = 0
"#;

/// The cells of the row `<tr id="{id}">`.
fn row(html: &str, id: &str) -> Vec<String> {
    let start = html
        .find(&format!("<tr id=\"{id}\">"))
        .unwrap_or_else(|| panic!("no row {id}"));
    let end = start + html[start..].find("</tr>").unwrap();
    html[start..end]
        .split("<td")
        .skip(1)
        .map(|cell| {
            let text = &cell[cell.find('>').unwrap() + 1..];
            text[..text.find("</td>").unwrap()].to_string()
        })
        .collect()
}

/// The header cells of `<table id="{id}">`.
fn header(html: &str, id: &str) -> Vec<String> {
    let start = html.find(&format!("<table id=\"{id}\">")).unwrap();
    let end = start + html[start..].find("</tr>").unwrap();
    html[start..end]
        .split("<th>")
        .skip(1)
        .map(|h| h.trim_end_matches("</th>").to_string())
        .collect()
}

fn run_report() -> (tempfile::TempDir, String) {
    report_of(CAMPAIGN)
}

/// The report of the campaign `text`, run in a temporary directory.
fn report_of(text: &str) -> (tempfile::TempDir, String) {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("campaign.toml");
    std::fs::write(&file, text).unwrap();
    let dir = tmp.path().join("out");
    run_campaign(&file, &dir);
    let printed = ok(tethermc(&["report", dir.to_str().unwrap()]));
    let path = dir.join("report.html");
    assert_eq!(printed.trim(), path.to_str().unwrap());
    let html = std::fs::read_to_string(path).unwrap();
    (tmp, html)
}

#[test]
fn report_holds_every_section_and_only_inline_pngs() {
    let (tmp, html) = run_report();
    assert!(html.starts_with("<!DOCTYPE html>") && html.ends_with("</html>\n"));
    // The paper's world has no environment budget.
    assert!(!html.contains("<section id=\"budget\">"));
    // Nor a crawler: no crawl panel.
    assert!(!html.contains("<section id=\"crawl\">"));
    for section in ["glance", "failures", "histograms", "drivers", "histories"] {
        assert!(
            html.contains(&format!("<section id=\"{section}\">")),
            "{section}"
        );
    }
    // What [set] fixed, against the design, and nothing else.
    assert_eq!(
        row(&html, "set-settle_eps_m"),
        [
            "settle_eps_m (m)",
            "0.02",
            "0.01",
            "settling tolerance on |eps|"
        ]
    );
    assert_eq!(html.matches("<tr id=\"set-").count(), 1);
    for table in [
        "campaign",
        "set",
        "dispersions",
        "status",
        "flags",
        "spearman",
        "spearman-two-sided",
        "drivers",
    ] {
        assert!(html.contains(&format!("<table id=\"{table}\">")), "{table}");
    }
    for dispersed in [
        "m3_kg",
        "reel_speed_factor1",
        "reel_speed_factor2",
        "theta_i_deg",
    ] {
        row(&html, &format!("dispersion-{dispersed}"));
        row(&html, &format!("driver-{dispersed}"));
    }
    // The other sampled inputs are listed with the dispersions, as they were drawn.
    for drawn in [
        "sensor_theta_bias_deg",
        "sensor_eps_bias_m",
        "sensor_length_bias_m",
        "m1_estimate_error",
        "m3_estimate_error",
    ] {
        row(&html, &format!("dispersion-{drawn}"));
    }
    assert_eq!(
        row(&html, "dispersion-sensor_eps_bias_m")[1..3],
        ["normal".to_string(), "mean = 0, sd = 0.001".to_string()]
    );
    // Inputs the same in every case (the biases left at 0) are named, not ranked.
    assert!(
        html.contains("Not analysed, being the same in every case: sensor_theta_bias_deg, sensor_length_bias_m."),
        "constant inputs"
    );
    for constant in ["sensor_theta_bias_deg", "sensor_length_bias_m"] {
        assert!(
            !html.contains(&format!("<tr id=\"driver-{constant}\">")),
            "{constant}"
        );
    }
    row(&html, "driver-sensor_eps_bias_m");
    // Both tethers' reel speeds dispersed: their ratio is ranked too.
    row(&html, "driver-reel_speed_factor1/reel_speed_factor2");
    // 16 cases: the smaller of the failed and passed groups has fewer than 10, and the
    // ranking says so.
    let dir = tmp.path().join("out");
    let failed: usize = query_csv(&dir, "SELECT failures FROM summary WHERE name = 'failed'")[0][0]
        .parse()
        .unwrap();
    assert!(
        (2..=8).contains(&failed),
        "{failed} of 16 failed: a mix is needed"
    );
    assert!(
        html.contains(&format!("Caution: only {failed} cases failed")),
        "no small-group caution"
    );
    // Self-contained: every src is a data URI, nothing links out.
    assert_eq!(
        html.matches("src=\"").count(),
        html.matches("src=\"data:image/png;base64,").count()
    );
    for outside in ["http:", "https:", "<script", "<link"] {
        assert!(!html.contains(outside), "{outside}");
    }
    // Flags, five histograms, the scatter plot, five time histories.
    let images: Vec<&str> = html
        .split("src=\"data:image/png;base64,")
        .skip(1)
        .map(|s| &s[..s.find('"').unwrap()])
        .collect();
    assert_eq!(images.len(), 12);
    use base64::Engine as _;
    for b64 in images {
        let bytes = base64::engine::general_purpose::STANDARD
            .decode(b64)
            .unwrap();
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut pixels = vec![0; reader.output_buffer_size()];
        let frame = reader.next_frame(&mut pixels).unwrap();
        assert_eq!((frame.width, frame.height), SIZE);
    }
    // Titles say what is shown and the axes carry units: the alt text of each figure.
    for text in [
        "Horizontal axis: settling time (s); vertical axis: cases.",
        "Horizontal axis: residual acceleration |a_lab|, RMS (g)",
        "Horizontal axis: minimum tension T1 (N)",
        "Horizontal axis: minimum tension T2 (N)",
        "Horizontal axis: total slack time (s)",
        "Horizontal axis: flag; vertical axis: probability of failure.",
        "vertical axis: libration angle θ (deg).",
        "vertical axis: lateral displacement ε (m).",
        "vertical axis: tether 1 length l1 (m).",
        "vertical axis: tension in tether 1 T1 (N).",
        "vertical axis: residual acceleration |a_lab| (g).",
    ] {
        assert!(html.contains(text), "{text}");
    }
    // The nominal case is marked in every histogram.
    assert!(!html.contains("nominal case has no value"));
}

#[test]
fn report_tables_equal_tethermc_query() {
    let (tmp, html) = run_report();
    let dir = tmp.path().join("out");
    let flags = query_csv(&dir, FLAG_SQL);
    assert_eq!(flags.len(), 9, "eight flags and failed");
    for fields in &flags {
        let expect: Vec<String> = fields.iter().map(|f| formatted(f)).collect();
        assert_eq!(row(&html, &format!("flags-{}", fields[0])), expect);
    }
    let failed = flags.iter().find(|f| f[0] == "failed").unwrap();
    assert_ne!(failed[1], "0", "the test campaign has failures: {failed:?}");
    for fields in query_csv(&dir, STATUS_SQL) {
        let expect: Vec<String> = fields.iter().map(|f| formatted(f)).collect();
        assert_eq!(row(&html, &format!("status-{}", fields[0])), expect);
    }
    // A Spearman cell against the same pairs read back with a query: (the input, as `expr`
    // computes it from the columns; tension_min_1_n) over the cases that ran.
    let columns = header(&html, "spearman");
    let pairs = |expr: &str| -> (Vec<f64>, Vec<f64>) {
        let sql = format!(
            "SELECT {expr} AS x, tension_min_1_n FROM cases WHERE status = 'ok' ORDER BY case_id"
        );
        query_csv(&dir, &sql)
            .iter()
            .map(|p| (p[0].parse::<f64>().unwrap(), p[1].parse::<f64>().unwrap()))
            .unzip()
    };
    let position = |column: &str| columns.iter().position(|c| c == column).unwrap();
    let k = position("reel_speed_factor1");
    let (x, y) = pairs("reel_speed_factor1");
    let rho = spearman(&x, &y).unwrap();
    assert_eq!(row(&html, "rho-tension_min_1_n")[k], number(rho));
    // The ratio of the two tethers' reel speeds, as a query computes it.
    let (r, _) = pairs("reel_speed_factor1 / reel_speed_factor2");
    assert_eq!(
        row(&html, "rho-tension_min_1_n")[position("reel_speed_factor1/reel_speed_factor2")],
        number(spearman(&r, &y).unwrap())
    );
    // ... and of the same input's distance from its median.
    let mut sorted = x.clone();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    let distance: Vec<f64> = x.iter().map(|v| (v - median).abs()).collect();
    let rho2 = spearman(&distance, &y).unwrap();
    assert_eq!(row(&html, "rho2-tension_min_1_n")[k], number(rho2));
    assert_ne!(number(rho2), number(rho));
}

#[test]
fn report_on_a_missing_directory_is_bad_input() {
    let out = tethermc(&["report", "/nonexistent/campaign"]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("/nonexistent/campaign"), "{stderr}");
}

/// A campaign in which no case, the nominal neither, runs to its end still has a report, and
/// it says why the nominal case is missing from the plots instead of claiming to draw it.
#[test]
fn a_campaign_where_nothing_ran_reports_what_is_missing() {
    let (_tmp, html) = report_of(
        "name = \"nothing\"\nscenario = \"stationkeeping\"\ncases = 3\nseed = 1\n\
         duration_s = 1500\n[integrator]\nmax_rhs_evals = 300\n",
    );
    assert!(
        html.contains("The nominal case failed to run, so it is not marked: budget of 300"),
        "histograms"
    );
    assert!(
        html.contains("The worst cases: none (the nominal case is not drawn: it failed to run"),
        "histories"
    );
    assert!(!html.contains("The nominal case (rerun"));
    assert!(html.contains("No input varies from case to case."));
}

/// A link standing where the page goes is replaced by the page, not followed: the file it
/// names (someone's notes) is left as it was.
#[test]
fn a_link_in_the_pages_place_is_replaced_not_followed() {
    let (tmp, first) = run_report();
    let dir = tmp.path().join("out");
    let notes = tmp.path().join("notes.txt");
    std::fs::write(&notes, "mine").unwrap();
    let page = dir.join("report.html");
    std::fs::remove_file(&page).unwrap();
    std::os::unix::fs::symlink(&notes, &page).unwrap();
    ok(tethermc(&["report", dir.to_str().unwrap()]));
    assert_eq!(std::fs::read_to_string(&notes).unwrap(), "mine");
    assert!(!page.symlink_metadata().unwrap().file_type().is_symlink());
    assert_eq!(std::fs::read_to_string(&page).unwrap().len(), first.len());
}

#[test]
fn an_environment_campaign_reports_its_nominal_micro_g_budget() {
    // Exact gravity, drag and crew activity on: each has its line, and exact gravity's is the
    // gradient at Eq. 1's offset, 3 Omega^2 l_oc (the lab at the C.M.).
    let text = r#"
name = "environment"
scenario = "stationkeeping"
cases = 2
seed = 5
duration_s = 3000
[set]
exact_gravity = true
drag = true
station_psd_n2_per_hz = 1.0
[dispersions]
density_factor = { dist = "lognormal", median = 1.0, sigma = 0.7 }
"#;
    let (_tmp, html) = report_of(text);
    assert!(html.contains("<section id=\"budget\">"));
    let g = |id: &str| -> f64 {
        let cells = row(&html, id);
        cells[1].trim_end_matches(" g").parse().unwrap()
    };
    let mut p = tethermc::physics::params::Params::nominal(
        tethermc::physics::params::Scenario::Stationkeeping,
    );
    p.exact_gravity = true;
    let l_oc = tethermc::physics::scenario::station_keeping_equilibrium(&p)
        .cm_z_m
        .abs();
    let w = p.omega_rad_s();
    let floor_g = 3.0 * w * w * l_oc / tethermc::physics::constants::G0_M_S2;
    let exact = g("budget-exact-gravity");
    assert!((exact / floor_g - 1.0).abs() < 0.02, "{exact} vs {floor_g}");
    // Drag: the system's deceleration, 4.6e-8 g at the defaults (MODEL.md, "Air drag").
    let drag = g("budget-drag");
    assert!((drag / 4.6e-8 - 1.0).abs() < 0.1, "{drag}");
    assert!(g("budget-crew-activity") > 1e-8);
    assert!(!html.contains("budget-eccentricity"), "e = 0 has no line");
}

#[test]
fn a_crawl_campaign_reports_its_crawler_panel() {
    let (tmp, html) = report_of(CRAWL_CAMPAIGN);
    assert!(html.contains("<section id=\"crawl\">"));
    // The distribution of the crawler's columns is the summary's, as a query gives it.
    let dir = tmp.path().join("out");
    let rows = query_csv(&dir, CRAWL_SQL);
    assert_eq!(rows.len(), 5, "{rows:?}");
    for fields in &rows {
        let expect: Vec<String> = fields.iter().map(|f| formatted(f)).collect();
        assert_eq!(row(&html, &format!("crawl-{}", fields[0])), expect);
    }
    // The nominal case's figures are those of the same run by `tethermc sim`.
    let sim = ok(tethermc(&[
        "sim",
        "crawl",
        "--set",
        "exact_gravity=1",
        "--json",
    ]));
    let metrics: serde_json::Value = serde_json::from_str(&sim).unwrap();
    let reach = metrics["g_reach_1pct_s"].as_f64().unwrap();
    let travel = metrics["crawl_travel_m"].as_f64().unwrap();
    assert!(reach > 0.0 && travel > 0.0, "{metrics}");
    let missed = metrics["g_targets_missed"].as_f64().unwrap();
    let said = format!(
        "every change of target that came within 1 % did so after at most {} s ({} never did",
        number(reach),
        number(missed)
    );
    assert!(html.contains(&said), "{said}");
    assert!(
        html.contains(&format!("the crawler travels {} m", number(travel))),
        "travel {travel}"
    );
    // Its acceleration against the target and the crawler's position are drawn.
    for text in [
        "Along-tether acceleration at the g-laboratory against the target. Horizontal axis: \
         time (s); vertical axis: along-tether acceleration a_along (g).",
        "Crawler position along the tether. Horizontal axis: time (s); vertical axis: crawler \
         displacement s toward the end platform (m).",
    ] {
        assert!(html.contains(text), "{text}");
    }
}

/// The trim alone (station-keeping with `trim = 1`, no profile): the panel is there, and says
/// there was no change of target instead of quoting reach times it does not have.
#[test]
fn a_trim_only_campaign_has_the_panel_without_targets() {
    let (_tmp, html) = report_of(
        "name = \"trim\"\nscenario = \"stationkeeping\"\ncases = 2\nseed = 4\n\
         duration_s = 3000\n[set]\ntrim = 1\nm1_kg = 91506\n",
    );
    assert!(html.contains("<section id=\"crawl\">"));
    assert!(html.contains("no change of target (the trim alone)"));
    assert!(!html.contains("every change of target"));
}
