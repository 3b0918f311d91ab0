//! The CSG family in the accuracy report (`bench::accuracy::output`): a
//! small real run of the family (the quick plan, 32 x 21 pixels), then its
//! section of `report.md` and its plots. Each measured row is one table
//! line with its own figures, and the two plots are written.

mod common;

use trazo::bench::accuracy::{csg, output, Plan};

#[test]
fn the_report_has_a_csg_table_line_per_row_and_its_plots() {
    let mut g = common::gpu();
    let report = csg::standalone(g.inner(), &Plan::quick()).unwrap();
    let rows: Vec<_> = report.rows.iter().filter(|r| r.knob == "csg").collect();
    // Two scenes; z-buffer CSG once, four voxel renderings at 8 and 32.
    assert_eq!(rows.len(), 2 * (1 + 4 * 2));
    let md = output::markdown(&report);
    let section = md
        .split("\n## ")
        .find(|s| s.starts_with("csg: "))
        .unwrap_or_else(|| panic!("no csg section in\n{md}"));
    assert!(section.contains("| scene | setting | strategy | error | voxels | compared px | mean depth error | max depth error | bytes | time ms |"), "{section}");
    assert!(section.contains("![csg](csg.svg)"), "{section}");
    assert!(section.contains("![csg cost](csg-cost.svg)"), "{section}");
    let lines: Vec<&str> = section
        .lines()
        .filter(|l| l.starts_with("| csg-part |") || l.starts_with("| csg-bowl |"))
        .collect();
    assert_eq!(lines.len(), rows.len(), "{section}");
    for (r, line) in rows.iter().zip(&lines) {
        let cells: Vec<&str> = line.trim_matches('|').split(" | ").map(str::trim).collect();
        assert_eq!(cells[0], r.scene);
        assert_eq!(cells[1], r.setting);
        assert_eq!(cells[2], r.strategy);
        assert_eq!(
            cells[3].parse::<f64>().unwrap(),
            r.metric("differing_px").unwrap()
        );
        assert_eq!(
            cells[4].parse::<f64>().unwrap(),
            r.metric("voxels").unwrap()
        );
        assert_eq!(
            cells[5].parse::<f64>().unwrap(),
            r.metric("compared_px").unwrap()
        );
        assert_eq!(cells[8].parse::<f64>().unwrap(), r.metric("bytes").unwrap());
    }
    let dir = std::env::temp_dir().join(format!("trazo-accuracy-csg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    csg::write_plot(&dir, &report).unwrap();
    output::write_csg_cost(&dir, &report).unwrap();
    for plot in ["csg.svg", "csg-cost.svg"] {
        let svg = std::fs::read_to_string(dir.join(plot)).unwrap();
        assert!(svg.contains("csg-part") || svg.contains("CSG"), "{plot}");
        assert!(!svg.contains("nothing measured"), "{plot}");
    }
    let cost = std::fs::read_to_string(dir.join("csg-cost.svg")).unwrap();
    assert!(
        cost.contains("z-buffer CSG (zcsg-depth)"),
        "no z-buffer series"
    );
    assert!(
        cost.contains("voxel octree (voxels-octree)"),
        "no octree series"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
