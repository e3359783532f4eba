//! The script's unit tests: parsing every action and error, and scheduling frames and seconds.

use super::*;

fn parse(text: &str) -> Script {
    Script::parse(text, "demo.txt").unwrap_or_else(|e| panic!("{e}"))
}

fn error(text: &str) -> String {
    match Script::parse(text, "demo.txt") {
        Ok(script) => panic!("{text:?} parsed: {:?}", script.events()),
        Err(e) => e.to_string(),
    }
}

fn timed(script: &Script) -> Vec<(Time, Action)> {
    script
        .events()
        .iter()
        .map(|e| (e.time, e.action.clone()))
        .collect()
}

#[test]
fn every_action_parses_to_its_event() {
    let script = parse(
        "0 view ao\n\
         0 orbit 12 -3.5\n\
         1 pan -4 2e1\n\
         2 dolly -1.5\n\
         3 look 0.25 .5\n\
         4 key down w\n\
         5 key up shift\n\
         6 press f\n\
         0.2s view ao-temporal\n\
         7 click ao.half_res\n\
         8 set pt.target_spp 64\n\
         8 set ao.radius inf\n\
         8 set ao.filter full\n\
         8 set ao.interleave false\n\
         9 resize 640 360\n\
         10 open scenes/a.gltf\n\
         11 screenshot out/shot.png\n\
         12 log  half res on\n\
         1 s quit\n",
    );
    use Action::*;
    use Time::{Frame, Seconds};
    let expected = vec![
        (Frame(0), View(super::View::Ao)),
        (Frame(0), Orbit { dx: 12.0, dy: -3.5 }),
        (Frame(1), Pan { dx: -4.0, dy: 20.0 }),
        (Frame(2), Dolly { steps: -1.5 }),
        (Frame(3), Look { dx: 0.25, dy: 0.5 }),
        (Frame(4), KeyDown(Key::W)),
        (Frame(5), KeyUp(Key::Shift)),
        (Frame(6), Press(Key::F)),
        (Seconds(0.2), View(super::View::AoTemporal)),
        (Frame(7), Click("ao.half_res".into())),
        (
            Frame(8),
            Set {
                name: "pt.target_spp".into(),
                value: Value::Number(64.0),
            },
        ),
        (
            Frame(8),
            Set {
                name: "ao.radius".into(),
                value: Value::Number(f64::INFINITY),
            },
        ),
        (
            Frame(8),
            Set {
                name: "ao.filter".into(),
                value: Value::Word("full".into()),
            },
        ),
        (
            Frame(8),
            Set {
                name: "ao.interleave".into(),
                value: Value::Bool(false),
            },
        ),
        (
            Frame(9),
            Resize {
                width: 640,
                height: 360,
            },
        ),
        (Frame(10), Open("scenes/a.gltf".into())),
        (Frame(11), Screenshot("out/shot.png".into())),
        (Frame(12), Log("half res on".into())),
        (Seconds(1.0), Quit),
    ];
    assert_eq!(timed(&script), expected);
    let lines: Vec<usize> = script.events().iter().map(|e| e.line).collect();
    assert_eq!(lines, (1..=19).collect::<Vec<_>>());
    assert_eq!(script.source_name(), "demo.txt");
}

#[test]
fn every_key_and_view_name_round_trips() {
    for key in Key::ALL {
        let script = parse(&format!("0 press {}", key.name()));
        assert_eq!(script.events()[0].action, Action::Press(key));
    }
    for view in View::ALL {
        let script = parse(&format!("0 view {}", view.name()));
        assert_eq!(script.events()[0].action, Action::View(view));
    }
}

#[test]
fn frames_and_seconds_schedule_to_their_frames_at_60_fps() {
    let script = parse(
        "0 log a\n\
         0.5s log b\n\
         1s log c\n\
         45 log d\n\
         2 s log e\n",
    );
    let mut scheduler = script.scheduler(HEADLESS_FRAME_DT);
    let frames: Vec<u64> = script
        .events()
        .iter()
        .map(|e| e.time.frame(HEADLESS_FRAME_DT))
        .collect();
    assert_eq!(frames, [0, 30, 60, 45, 120]);
    assert_eq!(scheduler.last_frame(), Some(120));

    let logs = |events: Vec<Event>| -> Vec<String> {
        events
            .into_iter()
            .map(|e| match e.action {
                Action::Log(text) => text,
                other => panic!("{other:?}"),
            })
            .collect()
    };
    assert_eq!(logs(scheduler.due(0)), ["a"]);
    assert_eq!(logs(scheduler.due(29)), Vec::<String>::new());
    assert_eq!(logs(scheduler.due(30)), ["b"]);
    // Frames 31..99 skipped: c (frame 60) and d (frame 45) both come now, in file order.
    assert_eq!(logs(scheduler.due(100)), ["c", "d"]);
    assert_eq!(logs(scheduler.due(100)), Vec::<String>::new());
    assert!(!scheduler.finished());
    assert_eq!(logs(scheduler.due(119)), Vec::<String>::new());
    assert_eq!(logs(scheduler.due(120)), ["e"]);
    assert!(scheduler.finished());
    assert_eq!(logs(scheduler.due(1000)), Vec::<String>::new());
}

#[test]
fn each_event_fires_exactly_once_whatever_frames_are_skipped() {
    let script = parse(
        "0 orbit 1 0\n0 orbit 2 0\n3 orbit 3 0\n0.1s orbit 4 0\n7 orbit 5 0\n\
         0.25s orbit 6 0\n30 orbit 7 0\n0.5s orbit 8 0\n",
    );
    for step in [1, 2, 3, 7, 16, 29, 31, 1000] {
        let mut scheduler = script.scheduler(HEADLESS_FRAME_DT);
        let mut fired = Vec::new();
        let mut frame = 0;
        while !scheduler.finished() {
            for event in scheduler.due(frame) {
                let at = event.time.frame(HEADLESS_FRAME_DT);
                assert!(at <= frame, "{event:?} fired at {frame}, before its frame");
                assert!(at + step > frame, "{event:?} fired at {frame}, a call late");
                fired.push(event.line);
            }
            frame += step;
            assert!(frame < 10_000, "the scheduler never finishes");
        }
        fired.sort_unstable();
        assert_eq!(fired, (1..=8).collect::<Vec<_>>(), "step {step}");
    }
}

#[test]
fn seconds_on_a_frame_fall_on_that_frame() {
    for k in 0..=6000u64 {
        let t = k as f64 / 60.0;
        let script = parse(&format!("{t}s quit"));
        assert_eq!(script.events()[0].time.frame(HEADLESS_FRAME_DT), k, "{t}s");
        assert_eq!(
            Time::Seconds(t + 1e-4).frame(HEADLESS_FRAME_DT),
            k + 1,
            "{t}s"
        );
    }
    assert_eq!(Time::Seconds(0.5).frame(1.0 / 30.0), 15);
    assert_eq!(Time::Seconds(0.01).frame(HEADLESS_FRAME_DT), 1);
}

#[test]
fn an_empty_script_is_finished_at_once() {
    let script = parse("# nothing\n\n");
    let mut scheduler = script.scheduler(HEADLESS_FRAME_DT);
    assert!(scheduler.finished());
    assert_eq!(scheduler.last_frame(), None);
    assert!(scheduler.due(0).is_empty());
}

#[test]
fn errors_name_the_file_the_line_the_text_and_the_problem() {
    let cases = [
        (
            "0 log ok\n\n# c\n3 orbitt 1 2\n",
            "demo.txt:4: \"3 orbitt 1 2\": unknown action \"orbitt\"",
        ),
        (
            "3 orbit 3",
            "demo.txt:1: \"3 orbit 3\": orbit needs DX and DY",
        ),
        (
            "0 set ao.radius",
            "demo.txt:1: \"0 set ao.radius\": set needs",
        ),
        ("0 press", "demo.txt:1: \"0 press\": press needs a key name"),
        (
            "0 open   # where?",
            "demo.txt:1: \"0 open\": open needs a PATH",
        ),
        (
            "0 quit now",
            "demo.txt:1: \"0 quit now\": quit takes no arguments",
        ),
        ("0 dolly 1 2", "dolly takes only STEPS, not also \"2\""),
        (
            "0 log\n1 dolly lots",
            "demo.txt:2: \"1 dolly lots\": dolly STEPS must be a number, not \"lots\"",
        ),
        ("0 orbit 1 inf", "orbit DY must be a number, not \"inf\""),
        ("0 pan 1e999 0", "pan DX must be a number"),
        ("0 set pt.target_spp 6x4", "bad value \"6x4\""),
        (
            "0 resize -640 480",
            "demo.txt:1: \"0 resize -640 480\": resize W must be a positive whole number",
        ),
        ("0 resize 640 0", "resize H must be a positive whole number"),
        (
            "0 resize 640.5 480",
            "resize W must be a positive whole number",
        ),
        (
            "10 quit\n\n5 quit",
            "demo.txt:3: \"5 quit\": time goes backwards: frame 5 after frame 10 on line 1",
        ),
        (
            "0.5s log\n0 log\n0.25s log",
            "demo.txt:3: \"0.25s log\": time goes backwards: 0.25s after 0.5s on line 1",
        ),
        (
            "0 set AO.radius 1",
            "demo.txt:1: \"0 set AO.radius 1\": bad setting name \"AO.radius\"",
        ),
        ("0 click ao..half_res", "bad setting name \"ao..half_res\""),
        ("0 click ao.", "bad setting name"),
        ("0 click ao.2x", "bad setting name"),
        ("0 click ao-half", "bad setting name"),
        ("orbit 3 4", "demo.txt:1: \"orbit 3 4\": no time"),
        (
            "2.5 quit",
            "bad time \"2.5\": a frame number is a whole number",
        ),
        ("-1 quit", "bad time \"-1\": times start at 0"),
        ("-1s quit", "bad time \"-1s\": seconds are a number from 0"),
        ("soon quit", "bad time \"soon\""),
        ("12", "demo.txt:1: \"12\": no action after the time"),
        ("0 key press w", "key takes down or up, not \"press\""),
        ("0 key down x", "unknown key \"x\""),
        ("0 view ao_raw", "unknown view \"ao_raw\""),
        ("0 Orbit 1 2", "unknown action \"Orbit\""),
    ];
    for (text, expected) in cases {
        let message = error(text);
        assert!(
            message.contains(expected),
            "{text:?}: {message:?} lacks {expected:?}"
        );
        assert!(message.starts_with("demo.txt:"), "{message}");
    }
}

#[test]
fn frame_and_seconds_times_may_interleave() {
    let script = parse("30 log a\n0.1s log b\n30 log c\n0.1s log d");
    assert_eq!(script.events().len(), 4);
}

#[test]
fn comments_and_blank_lines_are_ignored() {
    let script = parse(
        "\u{feff}# a header\r\n\
         \r\n\
         \t   \n\
         0 orbit 1 2   # drag right\r\n\
         #0 quit\n\
         \n\
         \x20 5   log   two words  # not this\n",
    );
    assert_eq!(
        timed(&script),
        [
            (Time::Frame(0), Action::Orbit { dx: 1.0, dy: 2.0 }),
            (Time::Frame(5), Action::Log("two words".into())),
        ]
    );
    let lines: Vec<usize> = script.events().iter().map(|e| e.line).collect();
    assert_eq!(lines, [4, 7]);
}

#[test]
fn paths_keep_their_spaces() {
    let script = parse(
        "0 open   my scenes/the  helmet.glb   # comment\n\
         1 screenshot out dir/shot 1.png\n",
    );
    assert_eq!(
        timed(&script),
        [
            (
                Time::Frame(0),
                Action::Open("my scenes/the  helmet.glb".into())
            ),
            (
                Time::Frame(1),
                Action::Screenshot("out dir/shot 1.png".into())
            ),
        ]
    );
}

#[test]
fn load_reads_a_file_and_names_it_in_errors() {
    let dir = std::env::temp_dir().join(format!("vkrt-script-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let good = dir.join("good.txt");
    std::fs::write(&good, "0 view depth\n0.5s quit\n").unwrap();
    let script = Script::load(&good).unwrap();
    assert_eq!(script.source_name(), good.display().to_string());
    assert_eq!(script.events().len(), 2);

    let bad = dir.join("bad.txt");
    std::fs::write(&bad, "0 view depth\n\n1 fly\n").unwrap();
    let message = Script::load(&bad).unwrap_err().to_string();
    assert!(
        message.starts_with(&format!("{}:3: \"1 fly\": unknown action", bad.display())),
        "{message}"
    );

    let missing = dir.join("missing.txt");
    match Script::load(&missing) {
        Err(ScriptError::Io { path, .. }) => assert_eq!(path, missing),
        other => panic!("{other:?}"),
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
