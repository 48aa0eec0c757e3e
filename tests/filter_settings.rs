//! One set of filter settings for both particle filters: the generic filter
//! and FastSLAM take the same `FilterSettings` and refuse a bad one with the
//! same error, naming the same field.

use metapf::filter::{FilterBuilder, FilterSettings};
use metapf::model::library::Ungm;
use metapf::optim::config::from_toml_str;
use metapf::slam::estimators::fastslam::FastSlamBuilder;
use metapf::slam::maps::map::Map;
use metapf::slam::maps::store::TreeStore;
use metapf::slam::simulation::sim::{SimConfig, simulate};

#[test]
fn both_filters_refuse_a_bad_setting_with_the_same_error() {
    let log = simulate(&Map::builtin(), &SimConfig::paper(), 7).unwrap();
    let mut bad_optimizer = metapf::optim::presets::de_fastslam();
    bad_optimizer.g_max = 0;
    let base = FilterSettings::new(20);
    let cases: Vec<(FilterSettings, &str)> = vec![
        (
            FilterSettings {
                particles: 0,
                ..base.clone()
            },
            "particles",
        ),
        (
            FilterSettings {
                ess_threshold: 1.5,
                ..base.clone()
            },
            "ess_threshold",
        ),
        (
            FilterSettings {
                ess_threshold: f64::NAN,
                ..base.clone()
            },
            "ess_threshold",
        ),
        (
            FilterSettings {
                box_sigmas: -1.0,
                ..base.clone()
            },
            "box_sigmas",
        ),
        (
            FilterSettings {
                optimizer: Some(Box::new(bad_optimizer)),
                ..base.clone()
            },
            "g_max",
        ),
    ];
    for (settings, field) in cases {
        let generic = FilterBuilder::new(Ungm::default())
            .settings(settings.clone())
            .build();
        let slam = FastSlamBuilder::new(&log)
            .settings(settings.clone())
            .build::<TreeStore>();
        let (Err(a), Err(b)) = (generic, slam) else {
            panic!("{settings:?} was accepted by a filter");
        };
        assert_eq!(a.to_string(), b.to_string());
        match a {
            metapf::Error::InvalidConfig { field: f, .. } => assert_eq!(f, field),
            other => panic!("{other}"),
        }
    }
}

#[test]
fn the_same_settings_build_both_filters() {
    let log = simulate(&Map::builtin(), &SimConfig::paper(), 7).unwrap();
    let settings = FilterSettings {
        seed: 5,
        optimizer: Some(from_toml_str("type = \"de\"\ng_max = 3").unwrap()),
        ..FilterSettings::new(12)
    };
    let pf = FilterBuilder::new(Ungm::default())
        .settings(settings.clone())
        .build()
        .unwrap();
    assert_eq!(pf.n(), 12);
    let f = FastSlamBuilder::new(&log)
        .settings(settings)
        .build::<TreeStore>()
        .unwrap();
    assert_eq!(f.particles().len(), 12);
}
