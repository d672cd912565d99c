//! `safezones._native`: the harness for Python. The package's Python layer (`safezones/`)
//! turns what this module returns (columns as lists, matrices as nested lists) into pandas
//! DataFrames and numpy arrays, and its errors into `safezones.SafezonesError`.
//!
//! A stopping strategy written in Python is registered by name ([`register`]); every
//! experiment loaded afterwards may name it in `[[approach]] strategy`, and
//! `Experiment.add_approach` adds it beside the file's approaches. Its `decide(ctx)` is called
//! with the GIL held; the batch itself runs with the GIL released, so the built-in approaches
//! run on every worker thread at once while Python decisions take turns.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use safezones::experiment::{run_experiment, run_one, BatchControl, Experiment, Plan, RunOptions};
use safezones::metrics::Metric;
use safezones::report::csv::{approach_order, RunRow, DIVERGED_COLUMN, FAULT_COLUMNS};
use safezones::report::timeseries::{trace_columns, TraceColumn};
use safezones::robot::{capsule_segments, forward_kinematics, rnea, RneaData, Terms};
use safezones::safety::stop::{StopFamily, StopTrajectory};
use safezones::safety::{Decision, DecisionContext, Registry, StopStrategy};
use safezones::sim::RunStatus;
use safezones::JointVec;

pyo3::create_exception!(
    _native,
    Error,
    PyValueError,
    "An input the harness refuses: args = (text, file, key, message)."
);

pyo3::create_exception!(
    _native,
    Interrupted,
    pyo3::exceptions::PyKeyboardInterrupt,
    "A batch stopped by Ctrl-C: args = (text, columns of the finished runs)."
);

/// A library error as [`Error`] with (text, file, key, message, kind): the Python layer raises
/// it as `SafezonesError` with those attributes (`FileNotFoundError` for a missing file). A
/// parse error's key is the one its message names (``key `a.b` `` or ``field `b` ``).
fn py_err(e: safezones::Error) -> PyErr {
    let text = e.to_string();
    let (file, key, message, kind) = match e {
        safezones::Error::Invalid { file, key, message } => (file, Some(key), message, "invalid"),
        safezones::Error::Parse { file, message } => {
            let key = named_key(&message);
            (file, key, message, "parse")
        }
        safezones::Error::Io { file, action, source } => {
            let kind = if source.kind() == std::io::ErrorKind::NotFound { "not-found" } else { "io" };
            (file, None, format!("{action}: {source}"), kind)
        }
        safezones::Error::Interrupted { file, finished } => {
            (file, None, format!("interrupted with {finished} runs finished"), "interrupted")
        }
    };
    Error::new_err((text, file.display().to_string(), key, message, kind))
}

/// The key a parser's message names: ``key `a.b` `` or ``field `b` ``.
fn named_key(message: &str) -> Option<String> {
    for marker in ["key `", "field `"] {
        if let Some(at) = message.find(marker) {
            let rest = &message[at + marker.len()..];
            if let Some(end) = rest.find('`') {
                return Some(rest[..end].to_string());
            }
        }
    }
    None
}

/// The Python thread identifiers of the worker threads inside a Python `decide` now (a Ctrl-C
/// raises KeyboardInterrupt in them, so that a decide that hangs ends too).
static IN_DECIDE: Mutex<Vec<std::os::raw::c_ulong>> = Mutex::new(Vec::new());

extern "C" {
    // Part of CPython's stable ABI (Python 3.2+).
    fn PyThread_get_thread_ident() -> std::os::raw::c_ulong;
}

/// Raises KeyboardInterrupt in every worker thread inside a Python `decide`.
fn interrupt_decides(_py: Python<'_>) {
    let threads = IN_DECIDE.lock().unwrap_or_else(|p| p.into_inner()).clone();
    for id in threads {
        // SAFETY: called with the GIL held (the `_py` token), with an exception type object
        // that lives for the interpreter; an identifier no longer running Python is ignored.
        unsafe {
            pyo3::ffi::PyThreadState_SetAsyncExc(id as std::os::raw::c_long, pyo3::ffi::PyExc_KeyboardInterrupt);
        }
    }
}

/// The Python strategies registered so far: (name, factory).
static PY_STRATEGIES: Mutex<Vec<(String, Py<PyAny>)>> = Mutex::new(Vec::new());

/// The built-in strategies and every registered Python one.
fn registry(py: Python<'_>) -> Registry {
    let mut registry = Registry::builtin();
    for (name, factory) in PY_STRATEGIES.lock().unwrap_or_else(|p| p.into_inner()).iter() {
        let (factory, strategy) = (Arc::new(factory.clone_ref(py)), name.clone());
        registry = registry
            .with_builder(name, Arc::new(move |params: &toml::Table| build_python(&factory, &strategy, params)));
    }
    registry
}

/// A Python strategy built from its `[approach.params]`: `factory(**params)`.
fn build_python(factory: &Arc<Py<PyAny>>, name: &str, params: &toml::Table) -> Result<Box<dyn StopStrategy>, String> {
    Python::attach(|py| {
        let kwargs = PyDict::new(py);
        for (k, v) in params {
            kwargs.set_item(k, toml_to_py(py, v).map_err(|e| e.to_string())?).map_err(|e| e.to_string())?;
        }
        let obj = factory.call(py, (), Some(&kwargs)).map_err(|e| format!("the Python strategy {name}: {e}"))?;
        if !obj.bind(py).hasattr("decide").unwrap_or(false) {
            return Err(format!("the Python strategy {name}: its object has no method decide(ctx)"));
        }
        let made = Made { factory: factory.clone(), kwargs: kwargs.unbind() };
        Ok(Box::new(PyStrategy { name: name.to_string(), obj, cache: Arc::default(), made: Some(Arc::new(made)) })
            as Box<dyn StopStrategy>)
    })
}

/// How a Python strategy was made: its factory and keyword arguments, called again for each
/// run ([`StopStrategy::for_run`]).
struct Made {
    factory: Arc<Py<PyAny>>,
    kwargs: Py<PyDict>,
}

/// Ends the run `diverged` with `cause`, without the panic hook's message and backtrace (the
/// runner catches the unwind; the cause is in runs.csv's `diverged_cause`).
fn fail_run(cause: String) -> ! {
    std::panic::resume_unwind(Box::new(cause))
}

/// A Python exception as the last lines of its traceback, on one line: where it was raised
/// and what.
fn traceback_tail(py: Python<'_>, e: &PyErr) -> String {
    let formatted = (|| -> PyResult<String> {
        let (kind, value, tb) = (e.get_type(py), e.value(py), e.traceback(py));
        let lines = py.import("traceback")?.call_method1("format_exception", (kind, value, tb))?;
        Ok(lines.extract::<Vec<String>>()?.concat())
    })()
    .unwrap_or_else(|_| e.to_string());
    // Python 3.11's caret lines (`~~^^^`) under the code say nothing in one line.
    let lines: Vec<&str> = formatted
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.chars().all(|c| matches!(c, '^' | '~' | ' ')))
        .collect();
    lines[lines.len().saturating_sub(3)..].join(" | ")
}

/// A stopping strategy written in Python: an object with `decide(ctx) -> Decision`.
struct PyStrategy {
    name: String,
    obj: Py<PyAny>,
    /// How to make a fresh instance for each run (None: this is one).
    made: Option<Arc<Made>>,
    /// `ctx.params` and `ctx.limits` as read-only Python mappings, made once: they are the
    /// same at every tick of a plan (checked).
    cache: Arc<Mutex<Cache>>,
}

#[derive(Default)]
struct Cache {
    params: Option<(safezones::safety::SupervisorParams, Py<PyAny>)>,
    limits: Option<(usize, Py<PyAny>)>,
}

/// `dict` as a read-only mapping (types.MappingProxyType).
fn read_only<'py>(dict: Bound<'py, PyDict>) -> PyResult<Py<PyAny>> {
    let py = dict.py();
    Ok(py.import("types")?.getattr("MappingProxyType")?.call1((dict,))?.unbind())
}

/// Gives a worker thread that Python does not know a Python thread state of its own, kept
/// while the thread lives with the GIL released: every decision then only takes the GIL,
/// instead of also creating and deleting a thread state (what taking the GIL on a thread
/// Python did not start does), about 10 µs a decision here. The state is deleted when the
/// thread ends (the runner's worker threads end with their batch).
fn keep_thread_state() {
    struct Kept {
        gil: pyo3::ffi::PyGILState_STATE,
        state: *mut pyo3::ffi::PyThreadState,
    }
    impl Drop for Kept {
        fn drop(&mut self) {
            // SAFETY: the state this thread made in keep_thread_state, still its own; undone
            // in the order it was made (take the GIL with it, then release and delete it).
            unsafe {
                if pyo3::ffi::Py_IsInitialized() != 0 {
                    pyo3::ffi::PyEval_RestoreThread(self.state);
                    pyo3::ffi::PyGILState_Release(self.gil);
                }
            }
        }
    }
    thread_local! { static KEPT: std::cell::RefCell<Option<Kept>> = const { std::cell::RefCell::new(None) }; }
    // A thread already known to Python (the caller's own, while `trace` runs on it) keeps
    // the state it has.
    // SAFETY: reads this thread's state pointer only.
    if unsafe { !pyo3::ffi::PyGILState_GetThisThreadState().is_null() } {
        return;
    }
    KEPT.with(|kept| {
        // SAFETY: on a thread without a thread state: Ensure makes one and takes the GIL,
        // SaveThread releases the GIL and keeps the state.
        let made = unsafe {
            let gil = pyo3::ffi::PyGILState_Ensure();
            Kept { gil, state: pyo3::ffi::PyEval_SaveThread() }
        };
        *kept.borrow_mut() = Some(made);
    });
}

/// This thread's Python thread identifier (what `threading.get_ident()` gives), read once.
fn this_thread_ident() -> std::os::raw::c_ulong {
    thread_local! { static ID: std::os::raw::c_ulong = unsafe { PyThread_get_thread_ident() }; }
    ID.with(|id| *id)
}

/// A run whose Python strategy could not be made: every decision ends the run with the cause.
struct Unmade(String);

impl StopStrategy for Unmade {
    fn decide(&self, _: &mut DecisionContext<'_>) -> Decision {
        fail_run(self.0.clone())
    }
}

impl StopStrategy for PyStrategy {
    /// A fresh object per run: `factory(**params)` again, so that nothing a strategy keeps
    /// leaks from one run into another.
    fn for_run(&self) -> Option<Box<dyn StopStrategy>> {
        let made = self.made.as_ref()?;
        keep_thread_state();
        Some(Python::attach(|py| {
            let obj = match made.factory.call(py, (), Some(made.kwargs.bind(py))) {
                Ok(obj) => obj,
                Err(e) => {
                    let cause =
                        format!("the Python strategy {}: its factory raised {}", self.name, traceback_tail(py, &e));
                    return Box::new(Unmade(cause)) as Box<dyn StopStrategy>;
                }
            };
            Box::new(PyStrategy { name: self.name.clone(), obj, cache: Arc::default(), made: None })
                as Box<dyn StopStrategy>
        }))
    }

    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        keep_thread_state();
        Python::attach(|py| {
            // The context lives for this call only: the handle Python gets is cut off from it
            // when decide returns, so a kept one raises instead of reading freed memory.
            let ptr = (ctx as *mut DecisionContext<'_>).cast::<DecisionContext<'static>>();
            let owner = std::thread::current().id();
            let handle = Py::new(py, Context { ptr, owner, cache: self.cache.clone() }).expect("a Context object");
            let id = this_thread_ident();
            IN_DECIDE.lock().unwrap_or_else(|p| p.into_inner()).push(id);
            let result = self.obj.call_method1(py, "decide", (handle.clone_ref(py),));
            {
                let mut inside = IN_DECIDE.lock().unwrap_or_else(|p| p.into_inner());
                if let Some(at) = inside.iter().position(|&t| t == id) {
                    inside.swap_remove(at);
                }
            }
            handle.borrow_mut(py).ptr = std::ptr::null_mut();
            // A strategy that raises, or returns no Decision, fails closed: the run ends
            // `diverged` with the cause (the runner catches the unwind).
            let result = result.unwrap_or_else(|e| {
                fail_run(format!("the Python strategy {} raised {}", self.name, traceback_tail(py, &e)))
            });
            match result.extract::<PyRef<'_, PyDecision>>(py) {
                Ok(d) => d.0,
                Err(_) => fail_run(format!(
                    "the Python strategy {} returned {} instead of a Decision (use ctx.decision(…))",
                    self.name,
                    result.bind(py).get_type().name().map_or("something".into(), |n| n.to_string())
                )),
            }
        })
    }
}

/// `register(name, factory)`: a Python strategy for every experiment loaded afterwards.
#[pyfunction]
fn register(py: Python<'_>, name: &str, factory: Py<PyAny>) -> PyResult<()> {
    if name.is_empty() || name.contains(char::is_whitespace) {
        return Err(PyValueError::new_err(format!("strategy name {name:?}: allowed: one word")));
    }
    if Registry::builtin().knows(name) {
        return Err(PyValueError::new_err(format!("strategy name {name:?} is a built-in strategy's")));
    }
    let mut list = PY_STRATEGIES.lock().unwrap_or_else(|p| p.into_inner());
    match list.iter_mut().find(|(n, _)| n == name) {
        Some(entry) => entry.1 = factory.clone_ref(py),
        None => list.push((name.to_string(), factory)),
    }
    Ok(())
}

/// `strategies()`: the names an experiment may use, built-in first.
#[pyfunction]
fn strategies(py: Python<'_>) -> String {
    registry(py).names()
}

fn toml_to_py(py: Python<'_>, v: &toml::Value) -> PyResult<Py<PyAny>> {
    Ok(match v {
        toml::Value::String(s) => s.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Integer(i) => i.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Float(f) => f.into_pyobject(py)?.into_any().unbind(),
        toml::Value::Boolean(b) => b.into_pyobject(py)?.to_owned().into_any().unbind(),
        toml::Value::Datetime(d) => d.to_string().into_pyobject(py)?.into_any().unbind(),
        toml::Value::Array(a) => {
            let list = PyList::empty(py);
            for x in a {
                list.append(toml_to_py(py, x)?)?;
            }
            list.into_any().unbind()
        }
        toml::Value::Table(t) => {
            let dict = PyDict::new(py);
            for (k, x) in t {
                dict.set_item(k, toml_to_py(py, x)?)?;
            }
            dict.into_any().unbind()
        }
    })
}

fn py_to_toml(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if let Ok(b) = v.extract::<bool>() {
        if v.is_instance_of::<pyo3::types::PyBool>() {
            return Ok(toml::Value::Boolean(b));
        }
    }
    if v.is_instance_of::<pyo3::types::PyInt>() {
        return Ok(toml::Value::Integer(v.extract()?));
    }
    if let Ok(f) = v.extract::<f64>() {
        return Ok(toml::Value::Float(f));
    }
    if let Ok(s) = v.extract::<String>() {
        return Ok(toml::Value::String(s));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut t = toml::Table::new();
        for (k, x) in d.iter() {
            t.insert(k.extract()?, py_to_toml(&x)?);
        }
        return Ok(toml::Value::Table(t));
    }
    if let Ok(items) = v.try_iter() {
        return Ok(toml::Value::Array(items.map(|x| py_to_toml(&x?)).collect::<PyResult<_>>()?));
    }
    Err(PyValueError::new_err(format!("{v}: allowed: a number, string, bool, list or dict")))
}

/// An experiment file, loaded and validated (`safezones.load`).
#[pyclass(name = "Experiment", module = "safezones._native")]
struct PyExperiment {
    inner: Experiment,
}

impl PyExperiment {
    /// The plans to run: (point index, its values by key) and the plan.
    fn plans(&self) -> Vec<(Option<PointValues>, &Plan)> {
        match &self.inner {
            Experiment::Single(p) => vec![(None, p.as_ref())],
            Experiment::Sweep(s) => s
                .points
                .iter()
                .map(|pt| {
                    let values = s.axes.iter().zip(&pt.values).map(|(a, v)| (a.key.clone(), v.clone())).collect();
                    (Some((pt.index, values)), &pt.plan)
                })
                .collect(),
        }
    }

    fn plan(&self, point: Option<usize>) -> PyResult<&Plan> {
        match (&self.inner, point) {
            (Experiment::Single(p), None) => Ok(p),
            (Experiment::Single(_), Some(_)) => Err(PyValueError::new_err("point: this experiment is not a sweep")),
            (Experiment::Sweep(s), Some(k)) => s.points.get(k).map(|p| &p.plan).ok_or_else(|| {
                PyValueError::new_err(format!("point {k}: allowed: 0..{} (the sweep's points)", s.points.len()))
            }),
            (Experiment::Sweep(s), None) => Err(PyValueError::new_err(format!(
                "point: this experiment is a sweep of {} points; allowed: point=0..{}",
                s.points.len(),
                s.points.len()
            ))),
        }
    }
}

fn joint_vec(values: &[f64], dof: usize, what: &str) -> PyResult<JointVec> {
    if values.len() != dof {
        return Err(PyValueError::new_err(format!("{what}: {} values, allowed: one per joint ({dof})", values.len())));
    }
    let mut v = JointVec::zeros();
    for (i, x) in values.iter().enumerate() {
        v[i] = *x;
    }
    Ok(v)
}

/// The robot's capsules at `q` in the base frame: one row (a_x, a_y, a_z, b_x, b_y, b_z, r) [m]
/// each (`Experiment.robot_capsules` and `Context.robot_capsules`).
fn robot_rows(robot: &safezones::robot::RobotModel, q: &JointVec) -> Vec<[f64; 7]> {
    let segments = capsule_segments(robot, &forward_kinematics(robot, q));
    segments.iter().zip(&robot.capsules).map(|(s, c)| [s.a.x, s.a.y, s.a.z, s.b.x, s.b.y, s.b.z, c.radius]).collect()
}

/// Every person's capsules of `human`, rows as [`robot_rows`].
fn human_rows(human: &safezones::human::HumanState) -> Vec<[f64; 7]> {
    human
        .capsules()
        .iter()
        .map(|c| {
            let (a, b) = (c.segment.a, c.segment.b);
            [a.x, a.y, a.z, b.x, b.y, b.z, c.radius]
        })
        .collect()
}

#[pymethods]
impl PyExperiment {
    /// The experiment's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// The experiment file.
    #[getter]
    fn file(&self) -> String {
        self.inner.file().display().to_string()
    }

    /// Whether the file has a `[sweep]`.
    #[getter]
    fn is_sweep(&self) -> bool {
        matches!(self.inner, Experiment::Sweep(_))
    }

    /// Simulations per approach (per point of a sweep).
    #[getter]
    fn simulations(&self) -> usize {
        self.plans()[0].1.spec.experiment.simulations
    }

    #[setter]
    fn set_simulations(&mut self, n: usize) -> PyResult<()> {
        self.inner.set_simulations(n).map_err(py_err)
    }

    /// The master seed: simulation i's task depends on (seed, i).
    #[getter]
    fn seed(&self) -> u64 {
        self.plans()[0].1.spec.experiment.seed
    }

    #[setter]
    fn set_seed(&mut self, seed: u64) -> PyResult<()> {
        self.inner.set_seed(seed).map_err(py_err)
    }

    /// Simulated time after which an unfinished run is a timeout [s].
    #[getter]
    fn timeout_s(&self) -> f64 {
        self.plans()[0].1.spec.experiment.timeout_s
    }

    #[setter]
    fn set_timeout_s(&mut self, timeout_s: f64) -> PyResult<()> {
        self.inner.set_timeout_s(timeout_s).map_err(py_err)
    }

    /// The approaches' names, in the experiment's order.
    #[getter]
    fn approaches(&self) -> Vec<String> {
        self.plans()[0].1.approaches.iter().map(|a| a.name.clone()).collect()
    }

    /// The sweep's points: one dict of the swept values each (empty for one experiment).
    #[getter]
    fn points(&self, py: Python<'_>) -> PyResult<Vec<Py<PyAny>>> {
        let mut out = Vec::new();
        for (point, _) in self.plans() {
            if let Some((_, values)) = point {
                let d = PyDict::new(py);
                for (k, v) in values {
                    d.set_item(k, toml_to_py(py, &v)?)?;
                }
                out.push(d.into_any().unbind());
            }
        }
        Ok(out)
    }

    /// Adds an approach after the file's: `strategy` a built-in or registered name, `params`
    /// its `[approach.params]`.
    #[pyo3(signature = (name, strategy, params=None))]
    fn add_approach(
        &mut self,
        py: Python<'_>,
        name: &str,
        strategy: &str,
        params: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<()> {
        let params = match params {
            Some(d) => match py_to_toml(d.as_any())? {
                toml::Value::Table(t) => t,
                _ => unreachable!("a dict converts to a table"),
            },
            None => toml::Table::new(),
        };
        let approach = safezones::experiment::spec::ApproachSpec::new(name, strategy, params);
        self.inner.add_approach(approach, &registry(py)).map_err(py_err)
    }

    /// Joint torques of eq. (8) [N·m] at (q, dq, ddq), one list per joint.
    #[pyo3(signature = (q, dq, ddq, gravity=true, friction=true, point=None))]
    fn rnea(
        &self,
        q: Vec<f64>,
        dq: Vec<f64>,
        ddq: Vec<f64>,
        gravity: bool,
        friction: bool,
        point: Option<usize>,
    ) -> PyResult<Vec<f64>> {
        let robot = &self.plan(point)?.robot;
        let n = robot.dof();
        let (q, dq, ddq) = (joint_vec(&q, n, "q")?, joint_vec(&dq, n, "dq")?, joint_vec(&ddq, n, "ddq")?);
        let mut data = RneaData::default();
        let tau = rnea(robot, &mut data, &q, &dq, &ddq, Terms { gravity, friction });
        Ok(tau.iter().take(n).copied().collect())
    }

    /// The robot's capsules at q in the base frame: one row (a_x, a_y, a_z, b_x, b_y, b_z, r) [m]
    /// per capsule.
    #[pyo3(signature = (q, point=None))]
    fn robot_capsules(&self, q: Vec<f64>, point: Option<usize>) -> PyResult<Vec<[f64; 7]>> {
        let robot = &self.plan(point)?.robot;
        Ok(robot_rows(robot, &joint_vec(&q, robot.dof(), "q")?))
    }

    /// The human's capsules at time t [s] in the robot base frame, rows as [`Self::robot_capsules`].
    #[pyo3(signature = (t, point=None))]
    fn human_capsules(&self, t: f64, point: Option<usize>) -> PyResult<Vec<[f64; 7]>> {
        Ok(human_rows(&self.plan(point)?.human.state_at(t)))
    }

    /// The names of the robot's capsules and of the human's.
    #[pyo3(signature = (point=None))]
    fn capsule_names(&self, point: Option<usize>) -> PyResult<(Vec<String>, Vec<String>)> {
        let plan = self.plan(point)?;
        let robot = plan.robot.capsules.iter().map(|c| c.name.clone()).collect();
        let human = safezones::human::HUMAN_CAPSULE_NAMES.iter().map(|s| s.to_string()).collect();
        Ok((robot, human))
    }

    fn __repr__(&self) -> String {
        let kind = match &self.inner {
            Experiment::Single(_) => "experiment".to_string(),
            Experiment::Sweep(s) => format!("sweep of {} points", s.points.len()),
        };
        format!(
            "<safezones.Experiment {:?} ({kind}), {} simulations, approaches {}>",
            self.name(),
            self.simulations(),
            self.approaches().join(", ")
        )
    }
}

/// `load(path)`: an experiment file with or without `[sweep]`, its strategies resolved among
/// the built-in and the registered Python ones.
#[pyfunction]
fn load(py: Python<'_>, path: std::path::PathBuf) -> PyResult<PyExperiment> {
    let inner = Experiment::load_with(&path, &registry(py)).map_err(py_err)?;
    Ok(PyExperiment { inner })
}

/// A sweep point's index and its values by key.
type PointValues = (usize, Vec<(String, toml::Value)>);

/// A run's row and the sweep point it belongs to (None for one experiment).
type PointRow<'a> = (Option<&'a PointValues>, RunRow);

/// One column of a table for the Python layer: a name and its values.
type Columns = Vec<(String, Py<PyAny>)>;

fn column<T: for<'py> IntoPyObject<'py> + Clone>(
    py: Python<'_>,
    name: &str,
    v: Vec<T>,
) -> PyResult<(String, Py<PyAny>)> {
    Ok((name.to_string(), PyList::new(py, v)?.into_any().unbind()))
}

/// A column of numbers, NaN where a value does not exist (a float column in pandas, as
/// `read_csv` reads an empty cell).
fn numbers(py: Python<'_>, name: &str, v: Vec<Option<f64>>) -> PyResult<(String, Py<PyAny>)> {
    column(py, name, v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
}

/// Rows as columns, named as in runs.csv (a sweep's rows led by `point` and its swept keys).
fn runs_columns(py: Python<'_>, rows: &[PointRow<'_>]) -> PyResult<Columns> {
    let mut cols = Columns::new();
    if let Some((Some((_, values)), _)) = rows.first() {
        cols.push(column(py, "point", rows.iter().map(|(p, _)| p.map(|p| p.0)).collect())?);
        for (i, (key, _)) in values.iter().enumerate() {
            let list = PyList::empty(py);
            for (p, _) in rows {
                list.append(toml_to_py(py, &p.expect("every row of a sweep has its point").1[i].1)?)?;
            }
            cols.push((key.clone(), list.into_any().unbind()));
        }
    }
    cols.push(column(py, "sim", rows.iter().map(|r| r.1.sim).collect())?);
    cols.push(column(py, "approach", rows.iter().map(|r| r.1.approach.clone()).collect())?);
    cols.push(column(py, "strategy", rows.iter().map(|r| r.1.strategy.clone()).collect())?);
    cols.push(column(py, "seed", rows.iter().map(|r| r.1.seed).collect())?);
    cols.push(column(py, "status", rows.iter().map(|r| r.1.status.as_str()).collect())?);
    type Fault = (safezones::sim::FaultReason, usize, f64);
    let fault = |f: fn(&Fault) -> f64| -> Vec<Option<f64>> { rows.iter().map(|r| r.1.fault.as_ref().map(f)).collect() };
    cols.push(column(py, FAULT_COLUMNS[0], rows.iter().map(|r| r.1.fault.map(|f| f.0.to_string())).collect())?);
    cols.push(numbers(py, FAULT_COLUMNS[1], fault(|f| (f.1 + 1) as f64))?);
    cols.push(numbers(py, FAULT_COLUMNS[2], fault(|f| f.2))?);
    cols.push(column(py, DIVERGED_COLUMN, rows.iter().map(|r| r.1.diverged_cause.clone()).collect())?);
    for m in Metric::ALL {
        cols.push(numbers(py, m.name(), rows.iter().map(|r| r.1.get(m)).collect())?);
    }
    Ok(cols)
}

/// `run(experiment, simulations=None, threads=None, out=None, force=False, resume=False,
/// progress=None)`: every run, as columns. Without `out` the runs are kept in memory only;
/// with it the results folder is written as `safezones run` writes it (reports and figures
/// included) and the rows are those of its runs.csv files; `resume` completes a folder an
/// interrupted batch left. `progress(done, total)` is called from this thread as runs finish.
///
/// Ctrl-C stops the batch: no further run starts, the runs in flight are dropped (a Python
/// `decide` running then gets KeyboardInterrupt), and [`Interrupted`] is raised with the
/// finished rows (with `out`, also in its runs.partial.csv, which `resume=True` completes).
#[pyfunction]
#[pyo3(signature = (experiment, simulations=None, threads=None, out=None, force=false, resume=false, progress=None))]
#[allow(clippy::too_many_arguments)]
fn run(
    py: Python<'_>,
    experiment: &mut PyExperiment,
    simulations: Option<usize>,
    threads: Option<usize>,
    out: Option<std::path::PathBuf>,
    force: bool,
    resume: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<Columns> {
    if resume && out.is_none() {
        return Err(Error::new_err((
            "resume: needs out, the folder an interrupted batch left".to_string(),
            String::new(),
            Some("resume".to_string()),
            "needs out, the folder an interrupted batch left".to_string(),
            "invalid",
        )));
    }
    let before = experiment.simulations();
    if let Some(n) = simulations {
        experiment.inner.set_simulations(n).map_err(py_err)?;
    }
    let result = run_rows(py, experiment, threads, out, force, resume, progress);
    if simulations.is_some() {
        experiment.inner.set_simulations(before).map_err(py_err)?;
    }
    result
}

/// What the batch thread gives back.
enum Batch {
    /// Into a folder: the runner's result.
    Folder(safezones::Result<()>),
    /// In memory: each job's row, None for a run not finished.
    Memory(Vec<Option<safezones::Result<RunRow>>>),
}

#[allow(clippy::too_many_arguments)]
fn run_rows(
    py: Python<'_>,
    experiment: &PyExperiment,
    threads: Option<usize>,
    out: Option<std::path::PathBuf>,
    force: bool,
    resume: bool,
    progress: Option<Py<PyAny>>,
) -> PyResult<Columns> {
    let plans = experiment.plans();
    let control = Arc::new(BatchControl::new());
    let jobs: Vec<(usize, usize, usize)> = plans
        .iter()
        .enumerate()
        .flat_map(|(k, (_, p))| {
            let n = p.approaches.len();
            (0..p.spec.experiment.simulations * n).map(move |j| (k, j / n, j % n))
        })
        .collect();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    // The batch runs on a thread of its own with the GIL released (Python strategies take it
    // per decision); this thread watches it: progress, and Ctrl-C through Python's handler.
    let (batch, watched) = std::thread::scope(|scope| {
        let worker = scope.spawn(|| match &out {
            Some(out) => {
                let opts = RunOptions::new(out).threads(threads).force(force).resume(resume).control(control.clone());
                Batch::Folder(run_experiment(&experiment.inner, &opts).and_then(
                    |finished| match finished.divergence() {
                        Some(e) => Err(e),
                        None => Ok(()),
                    },
                ))
            }
            None => {
                control.start(jobs.len());
                let slots: Vec<Mutex<Option<safezones::Result<RunRow>>>> =
                    jobs.iter().map(|_| Mutex::new(None)).collect();
                let next = AtomicUsize::new(0);
                pool.broadcast(|_| loop {
                    let i = next.fetch_add(1, Ordering::SeqCst);
                    if i >= jobs.len() || control.is_cancelled() {
                        return;
                    }
                    let (k, sim, a) = jobs[i];
                    let row = run_one(plans[k].1, sim, a).map(|o| o.row);
                    if control.is_cancelled() {
                        return; // in flight when stopped: interrupted, dropped
                    }
                    *slots[i].lock().unwrap_or_else(|p| p.into_inner()) = Some(row);
                    control.finished_one();
                });
                Batch::Memory(slots.into_iter().map(|m| m.into_inner().unwrap_or_else(|p| p.into_inner())).collect())
            }
        });
        let watched = watch(py, &worker, &control, progress.as_ref());
        (worker.join().unwrap_or_else(|p| std::panic::resume_unwind(p)), watched)
    });
    let interrupted = match watched {
        Watched::Finished => None,
        Watched::Interrupted(e) => Some(e),
        Watched::Failed(e) => return Err(e),
    };
    let rows: Vec<PointRow<'_>> = match (batch, &out) {
        (Batch::Folder(Err(safezones::Error::Interrupted { .. })), Some(out)) => {
            // What the folders' runs.partial.csv hold, in runs.csv's order.
            let mut rows = folder_rows(&plans, out, true)?;
            rows.sort_by_key(|(p, r)| (p.map(|p| p.0), r.sim, approach_index(&plans, p, &r.approach)));
            rows
        }
        (Batch::Folder(Err(e)), _) => return Err(py_err(e)),
        (Batch::Folder(Ok(())), Some(out)) => folder_rows(&plans, out, false)?,
        (Batch::Folder(Ok(())), None) => unreachable!("a folder batch has a folder"),
        (Batch::Memory(done), _) => {
            let mut rows = Vec::with_capacity(done.len());
            for ((k, _, _), row) in jobs.iter().zip(done) {
                match row {
                    Some(row) => rows.push((plans[*k].0.as_ref(), row.map_err(py_err)?)),
                    None if interrupted.is_some() => {}
                    None => unreachable!("every run of a batch not interrupted finished"),
                }
            }
            rows
        }
    };
    let columns = runs_columns(py, &rows)?;
    match interrupted {
        None => Ok(columns),
        Some(_) => {
            let text = match &out {
                Some(out) => format!(
                    "interrupted with {} runs finished: they are in {}'s runs.partial.csv; run(..., out=..., resume=True) completes it",
                    rows.len(),
                    out.display()
                ),
                None => format!("interrupted with {} runs finished (on this exception's runs)", rows.len()),
            };
            let cols = PyList::empty(py);
            for (name, values) in columns {
                cols.append((name, values))?;
            }
            Err(Interrupted::new_err((text, cols.unbind())))
        }
    }
}

/// How watching a batch ended.
enum Watched {
    Finished,
    /// Ctrl-C (the KeyboardInterrupt Python's handler raised).
    Interrupted(PyErr),
    /// The progress callback raised.
    Failed(PyErr),
}

/// Waits for `worker` with the GIL released, every 50 ms reporting progress and letting
/// Python's signal handlers run; on Ctrl-C (or a raising callback) stops the batch and waits
/// for the runs in flight to be dropped.
fn watch<T>(
    py: Python<'_>,
    worker: &std::thread::ScopedJoinHandle<'_, T>,
    control: &BatchControl,
    progress: Option<&Py<PyAny>>,
) -> Watched {
    let mut shown = (usize::MAX, usize::MAX);
    let mut ended = Watched::Finished;
    loop {
        let finished = worker.is_finished();
        if matches!(ended, Watched::Finished) {
            let now = control.progress();
            if let Some(callback) = progress.filter(|_| now != shown && now.1 > 0) {
                shown = now;
                if let Err(e) = callback.call1(py, now) {
                    control.cancel();
                    // Ctrl-C while the callback ran is raised in it.
                    ended = if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                        Watched::Interrupted(e)
                    } else {
                        Watched::Failed(e)
                    };
                }
            }
            if let Err(e) = py.check_signals() {
                control.cancel();
                ended = if e.is_instance_of::<pyo3::exceptions::PyKeyboardInterrupt>(py) {
                    Watched::Interrupted(e)
                } else {
                    Watched::Failed(e)
                };
            }
        }
        if !matches!(ended, Watched::Finished) {
            // Again while they last: a decide may catch the first.
            interrupt_decides(py);
        }
        if finished {
            return ended;
        }
        py.detach(|| std::thread::sleep(Duration::from_millis(50)));
    }
}

/// The rows of every plan's folder under `out`: runs.csv, or runs.partial.csv (`partial`).
fn folder_rows<'a>(
    plans: &'a [(Option<PointValues>, &Plan)],
    out: &std::path::Path,
    partial: bool,
) -> PyResult<Vec<PointRow<'a>>> {
    let folder = safezones::folder::ResultsFolder::new(out);
    let mut rows = Vec::new();
    for (point, _) in plans {
        let dir = match point {
            None => safezones::folder::ResultsFolder::new(out),
            Some((k, _)) => safezones::folder::ResultsFolder::new(folder.point(*k).dir()),
        };
        let file = if partial { dir.partial() } else { dir.runs() };
        if partial && !file.exists() {
            continue;
        }
        let read = safezones::report::csv::read_runs_exact(&file, partial).map_err(py_err)?;
        rows.extend(read.into_iter().map(|r| (point.as_ref(), r)));
    }
    Ok(rows)
}

/// The index of `approach` in its plan's order.
fn approach_index(plans: &[(Option<PointValues>, &Plan)], point: &Option<&PointValues>, approach: &str) -> usize {
    let plan = match point {
        Some(p) => plans.iter().find(|(q, _)| q.as_ref().map(|q| q.0) == Some(p.0)).map(|x| x.1),
        None => plans.first().map(|x| x.1),
    };
    plan.and_then(|p| p.approaches.iter().position(|a| a.name == approach)).unwrap_or(usize::MAX)
}

/// Rows back from columns named as in runs.csv (a DataFrame's, NaN and None for empty cells).
fn rows_from_columns(cols: &Bound<'_, PyDict>) -> PyResult<Vec<RunRow>> {
    let get = |name: &str| -> PyResult<Vec<Bound<'_, PyAny>>> {
        let col = cols.get_item(name)?.ok_or_else(|| {
            PyValueError::new_err(format!("column {name:?} missing; allowed: the columns of runs.csv"))
        })?;
        col.try_iter()?.collect()
    };
    let absent = |v: &Bound<'_, PyAny>| -> bool { v.is_none() || v.extract::<f64>().is_ok_and(f64::is_nan) };
    let number = |v: &Bound<'_, PyAny>| -> PyResult<Option<f64>> {
        if absent(v) {
            Ok(None)
        } else {
            v.extract().map(Some)
        }
    };
    // A name as text: an approach named `1` reads as a number from a CSV unless told otherwise.
    let name = |v: &Bound<'_, PyAny>| -> PyResult<String> {
        match (v.extract::<String>(), v.extract::<i64>()) {
            (Ok(s), _) => Ok(s),
            (_, Ok(i)) => Ok(i.to_string()),
            _ => Ok(v.str()?.to_string()),
        }
    };
    let text = |v: &Bound<'_, PyAny>| -> PyResult<Option<String>> {
        if absent(v) {
            Ok(None)
        } else {
            name(v).map(Some)
        }
    };
    let (sim, approach, strategy, seed, status) =
        (get("sim")?, get("approach")?, get("strategy")?, get("seed")?, get("status")?);
    let (reason, joint, at, cause) =
        (get(FAULT_COLUMNS[0])?, get(FAULT_COLUMNS[1])?, get(FAULT_COLUMNS[2])?, get(DIVERGED_COLUMN)?);
    let metrics: Vec<Vec<Bound<'_, PyAny>>> = Metric::ALL.iter().map(|m| get(m.name())).collect::<PyResult<_>>()?;
    let mut rows = Vec::with_capacity(sim.len());
    for i in 0..sim.len() {
        let status_text: String = status[i].extract()?;
        let status = RunStatus::parse(&status_text).ok_or_else(|| {
            PyValueError::new_err(format!("row {i}: status {status_text:?}; allowed: ok, timeout, diverged, fault"))
        })?;
        let fault = match (text(&reason[i])?, number(&joint[i])?, number(&at[i])?) {
            (Some(r), Some(j), Some(t)) => {
                let r = safezones::sim::FaultReason::parse(&r)
                    .ok_or_else(|| PyValueError::new_err(format!("row {i}: fault_reason {r:?} is not a reflex")))?;
                Some((r, j as usize - 1, t))
            }
            _ => None,
        };
        rows.push(RunRow {
            sim: sim[i].extract::<f64>()? as usize,
            approach: name(&approach[i])?,
            strategy: name(&strategy[i])?,
            seed: seed[i].extract()?,
            status,
            fault,
            diverged_cause: text(&cause[i])?,
            values: metrics.iter().map(|m| number(&m[i])).collect::<PyResult<_>>()?,
        });
    }
    Ok(rows)
}

/// `read_runs(path)`: a runs.csv (any version's: columns it lacks read empty) as the columns
/// `run` gives, so that a committed file and a fresh run compare alike.
#[pyfunction]
fn read_runs(py: Python<'_>, path: std::path::PathBuf) -> PyResult<Columns> {
    let rows = safezones::report::csv::read_runs(&path, false).map_err(py_err)?;
    let rows: Vec<PointRow<'_>> = rows.into_iter().map(|r| (None, r)).collect();
    runs_columns(py, &rows)
}

mod shipped {
    include!(concat!(env!("OUT_DIR"), "/bundled.rs"));
}

/// `bundled()`: the shipped robots, humans and experiments the wheel carries, as (path from the
/// repository's root, contents) pairs (the Python layer writes them out once and loads from
/// there).
#[pyfunction]
fn bundled(py: Python<'_>) -> PyResult<Vec<(String, Py<pyo3::types::PyBytes>)>> {
    Ok(shipped::FILES
        .iter()
        .map(|(name, data)| (name.to_string(), pyo3::types::PyBytes::new(py, data).unbind()))
        .collect())
}

/// `summary(columns)`: summary.csv's table of these runs, as columns.
#[pyfunction]
fn summary(py: Python<'_>, columns: &Bound<'_, PyDict>) -> PyResult<Columns> {
    let rows = rows_from_columns(columns)?;
    let table = safezones::report::table::summarize_runs(&rows, &approach_order(&rows));
    let stat = |f: &dyn Fn(&safezones::metrics::stats::Summary) -> f64| -> Vec<Option<f64>> {
        table.iter().map(|s| s.stats.as_ref().map(f)).collect()
    };
    Ok(vec![
        column(py, "approach", table.iter().map(|s| s.approach.clone()).collect())?,
        column(py, "strategy", table.iter().map(|s| s.strategy.clone()).collect())?,
        column(py, "metric", table.iter().map(|s| s.metric.name()).collect())?,
        column(py, "runs", table.iter().map(|s| s.runs.iter().sum::<usize>()).collect())?,
        column(py, "timeout", table.iter().map(|s| s.runs_with(RunStatus::Timeout)).collect())?,
        column(py, "diverged", table.iter().map(|s| s.runs_with(RunStatus::Diverged)).collect())?,
        column(py, "fault", table.iter().map(|s| s.runs_with(RunStatus::Fault)).collect())?,
        column(py, "n", table.iter().map(|s| s.stats.as_ref().map_or(0, |st| st.n)).collect())?,
        numbers(py, "mean", stat(&|st| st.mean))?,
        numbers(py, "std", stat(&|st| st.std))?,
        numbers(py, "min", stat(&|st| st.min))?,
        numbers(py, "max", stat(&|st| st.max))?,
    ])
}

/// `paired(columns)`: paired.csv's table of these runs (every pair of approaches, task by
/// task), as columns.
#[pyfunction]
fn paired(py: Python<'_>, columns: &Bound<'_, PyDict>) -> PyResult<Columns> {
    let rows = rows_from_columns(columns)?;
    let pairs = safezones::report::paired::pair_rows(&rows, &approach_order(&rows));
    let better = |m: Metric| match safezones::report::paired::better_of(m) {
        safezones::metrics::paired::Better::Lower => "lower",
        safezones::metrics::paired::Better::Higher => "higher",
    };
    Ok(vec![
        column(py, "first", pairs.iter().map(|p| p.first.clone()).collect())?,
        column(py, "second", pairs.iter().map(|p| p.second.clone()).collect())?,
        column(py, "metric", pairs.iter().map(|p| p.metric.name()).collect())?,
        column(py, "better", pairs.iter().map(|p| better(p.metric)).collect())?,
        column(py, "n", pairs.iter().map(|p| p.stats.n).collect())?,
        numbers(py, "mean_diff", pairs.iter().map(|p| p.stats.mean_diff).collect())?,
        numbers(py, "ci_lo", pairs.iter().map(|p| p.stats.ci.map(|c| c.0)).collect())?,
        numbers(py, "ci_hi", pairs.iter().map(|p| p.stats.ci.map(|c| c.1)).collect())?,
        numbers(py, "p_wilcoxon", pairs.iter().map(|p| p.stats.p_wilcoxon).collect())?,
        column(py, "first_better", pairs.iter().map(|p| p.stats.first_better).collect())?,
        column(py, "equal", pairs.iter().map(|p| p.stats.equal).collect())?,
    ])
}

/// `trace(experiment, sim, approach, point=None)`: one run's time series, as trace.csv's columns.
#[pyfunction]
#[pyo3(signature = (experiment, sim, approach, point=None))]
fn trace(
    py: Python<'_>,
    experiment: &PyExperiment,
    sim: usize,
    approach: &str,
    point: Option<usize>,
) -> PyResult<Columns> {
    let plan = experiment.plan(point)?;
    let a = plan.approaches.iter().position(|a| a.name == approach).ok_or_else(|| {
        let names: Vec<&str> = plan.approaches.iter().map(|a| a.name.as_str()).collect();
        PyValueError::new_err(format!("approach {approach:?}; allowed: {}", names.join(", ")))
    })?;
    if sim >= plan.spec.experiment.simulations {
        return Err(PyValueError::new_err(format!("sim {sim}; allowed: 0..{}", plan.spec.experiment.simulations)));
    }
    let one = py.detach(|| run_one(plan, sim, a)).map_err(py_err)?;
    trace_columns(&one.trace, &plan.human, plan.robot.dof())
        .into_iter()
        .map(|(name, col)| match col {
            TraceColumn::Numbers(v) => numbers(py, &name, v),
            TraceColumn::Text(v) => column(py, &name, v),
        })
        .collect()
}

/// What a Python strategy sees at one tick (valid only during the `decide` call it is given
/// to): the stop's start state, the supervisor's parameters, the robot's limits, and the
/// stops, checks and zones a Rust strategy has.
#[pyclass(name = "Context", module = "safezones._native")]
struct Context {
    ptr: *mut DecisionContext<'static>,
    /// The worker thread whose decide call the context belongs to.
    owner: std::thread::ThreadId,
    /// Its strategy's mappings of the parameters and limits.
    cache: Arc<Mutex<Cache>>,
}

// SAFETY: the pointer is dereferenced only by `Context::ctx`, on the thread that owns the
// context, while the decide call it was made for runs (it is nulled when the call returns).
unsafe impl Send for Context {}
unsafe impl Sync for Context {}

impl Context {
    fn ctx(&mut self) -> PyResult<&mut DecisionContext<'static>> {
        if self.ptr.is_null() || std::thread::current().id() != self.owner {
            return Err(PyRuntimeError::new_err("a Context is valid only during the decide(ctx) call it was given to"));
        }
        // SAFETY: non-null only while the decide call that owns the context runs on this
        // thread (PyStrategy::decide), and `&mut self` keeps the borrow exclusive.
        Ok(unsafe { &mut *self.ptr })
    }
}

fn family(name: &str) -> PyResult<StopFamily> {
    Ok(match name {
        "return-to-start" => StopFamily::ReturnToStart,
        "glide" => StopFamily::Glide,
        "brake" => StopFamily::Brake,
        "along-path" => StopFamily::AlongPath,
        other => {
            return Err(PyValueError::new_err(format!(
                "stop family {other:?}; allowed: return-to-start, glide, brake, along-path"
            )))
        }
    })
}

fn joints(v: &JointVec, n: usize) -> Vec<f64> {
    v.iter().take(n).copied().collect()
}

#[pymethods]
impl Context {
    /// The robot's number of joints.
    #[getter]
    fn dof(&mut self) -> PyResult<usize> {
        Ok(self.ctx()?.model.dof())
    }

    /// The predicted state at t0 + t_r where a stop starts: (q, dq, ddq), one list each.
    fn stop_start(&mut self) -> PyResult<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        let ctx = self.ctx()?;
        let (s, n) = (ctx.stop_start(), ctx.model.dof());
        Ok((joints(&s.q, n), joints(&s.dq, n), joints(&s.ddq, n)))
    }

    /// The supervisor's parameters, as `[supervisor]` keys (a read-only mapping).
    #[getter]
    fn params(&mut self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let params = *self.ctx()?.params;
        let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((p, mapping)) = &cache.params {
            if *p == params {
                return Ok(mapping.clone_ref(py));
            }
        }
        let value = toml::Value::try_from(params).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
        let dict = toml_to_py(py, &value)?.into_bound(py).cast_into::<PyDict>()?;
        let mapping = read_only(dict)?;
        cache.params = Some((params, mapping.clone_ref(py)));
        Ok(mapping)
    }

    /// The robot's limits per joint: q_min, q_max [rad], dq_max [rad/s], ddq_max [rad/s²],
    /// tau_max [N·m] (a read-only mapping of lists).
    #[getter]
    fn limits(&mut self, py: Python<'_>) -> PyResult<Py<PyAny>> {
        let cache = self.cache.clone();
        let ctx = self.ctx()?;
        let model = ctx.model as *const _ as usize;
        let mut cache = cache.lock().unwrap_or_else(|p| p.into_inner());
        if let Some((m, mapping)) = &cache.limits {
            if *m == model {
                return Ok(mapping.clone_ref(py));
            }
        }
        let (l, n) = (&ctx.model.limits, ctx.model.dof());
        let d = PyDict::new(py);
        d.set_item("q_min", joints(&l.q_min, n))?;
        d.set_item("q_max", joints(&l.q_max, n))?;
        d.set_item("dq_max", joints(&l.dq_max, n))?;
        d.set_item("ddq_max", joints(&l.ddq_max, n))?;
        d.set_item("tau_max", joints(&l.tau_max, n))?;
        let mapping = read_only(d)?;
        cache.limits = Some((model, mapping.clone_ref(py)));
        Ok(mapping)
    }

    /// The tick's time t0 [s] since the run's start (None in a context built without a
    /// supervisor).
    #[getter]
    fn time_s(&mut self) -> PyResult<Option<f64>> {
        Ok(self.ctx()?.ahead.as_ref().map(|a| a.t0))
    }

    /// The human as the supervisor perceives him at this tick, in the robot base frame: one row
    /// (a_x, a_y, a_z, b_x, b_y, b_z, radius) [m] per capsule, six per person, person after
    /// person (`human_age_s` old).
    fn human_capsules(&mut self) -> PyResult<Vec<[f64; 7]>> {
        Ok(human_rows(self.ctx()?.human))
    }

    /// The robot's capsules, rows as `human_capsules`, at joint positions `q` (default: the
    /// stop's start state, where the zones are placed).
    #[pyo3(signature = (q=None))]
    fn robot_capsules(&mut self, q: Option<Vec<f64>>) -> PyResult<Vec<[f64; 7]>> {
        let ctx = self.ctx()?;
        let q = match q {
            Some(q) => joint_vec(&q, ctx.model.dof(), "q")?,
            None => ctx.stop_start().q,
        };
        Ok(robot_rows(ctx.model, &q))
    }

    /// How old the perceived human is [s] (0 with perfect perception).
    #[getter]
    fn human_age_s(&mut self) -> PyResult<f64> {
        Ok(self.ctx()?.human_age_s)
    }

    /// The path speed κ this context was predicted under.
    #[getter]
    fn speed(&mut self) -> PyResult<f64> {
        Ok(self.ctx()?.speed)
    }

    /// Whether the stop of `family` and duration `t_s` meets eq. (7) and the joint limits.
    fn feasible_in(&mut self, family_name: &str, t_s: f64) -> PyResult<bool> {
        let f = family(family_name)?;
        Ok(self.ctx()?.feasible_in(f, t_s))
    }

    /// The stop of `family` and duration `t_s` from the stop's start.
    fn stop(&mut self, family_name: &str, t_s: f64) -> PyResult<PyStop> {
        let f = family(family_name)?;
        let ctx = self.ctx()?;
        if f == StopFamily::AlongPath && ctx.ahead.is_none() {
            return Err(PyValueError::new_err("along-path: this context has no motion ahead"));
        }
        Ok(PyStop(ctx.stop(f, t_s)))
    }

    /// Zone radii r_SZ [m] of the four robot capsules for `stop`, directed at the human (eq. 9)
    /// or not.
    #[pyo3(signature = (stop, directed=true))]
    fn zone_radii(&mut self, stop: &PyStop, directed: bool) -> PyResult<Vec<f64>> {
        Ok(self.ctx()?.zone_radii(&stop.0, directed).to_vec())
    }

    /// The decision to engage `stop` with zones `radii` (`feasible`: whether a search found it
    /// feasible; None for a strategy that searches nothing).
    #[pyo3(signature = (stop, radii, feasible=None))]
    fn decision(&mut self, stop: &PyStop, radii: Vec<f64>, feasible: Option<bool>) -> PyResult<PyDecision> {
        let radii: [f64; 4] = radii
            .try_into()
            .map_err(|r: Vec<f64>| PyValueError::new_err(format!("radii: {} values, allowed: 4", r.len())))?;
        Ok(PyDecision(self.ctx()?.decision(stop.0, radii, feasible)))
    }

    /// The paper's decision: its stop (back to where it starts) of `t_s` with zones `radii`.
    #[pyo3(signature = (t_s, radii, feasible=None))]
    fn paper_decision(&mut self, t_s: f64, radii: Vec<f64>, feasible: Option<bool>) -> PyResult<PyDecision> {
        let stop = PyStop(self.ctx()?.stop(StopFamily::ReturnToStart, t_s));
        self.decision(&stop, radii, feasible)
    }

    /// What the built-in strategy `name` (with its default parameters) decides here: approach
    /// (1) is `optimal`, the paper's.
    fn decide_as(&mut self, name: &str) -> PyResult<PyDecision> {
        let strategy = Registry::builtin().build(name, &toml::Table::new()).map_err(PyValueError::new_err)?;
        Ok(PyDecision(strategy.decide(self.ctx()?)))
    }
}

/// A stop trajectory (from `Context.stop`).
#[pyclass(frozen, name = "Stop", module = "safezones._native")]
struct PyStop(StopTrajectory);

#[pymethods]
impl PyStop {
    fn __repr__(&self) -> String {
        format!("<safezones.Stop t_s={:.4} s>", self.0.duration())
    }

    /// Its duration t_s [s].
    #[getter]
    fn duration(&self) -> f64 {
        self.0.duration()
    }
}

/// A strategy's decision (from `Context.decision`).
#[pyclass(frozen, name = "Decision", module = "safezones._native")]
struct PyDecision(Decision);

#[pymethods]
impl PyDecision {
    fn __repr__(&self) -> String {
        let radii: Vec<String> = self.0.radii_m.iter().map(|r| format!("{r:.4}")).collect();
        let feasible = match self.0.feasible {
            Some(true) => "True",
            Some(false) => "False",
            None => "None",
        };
        format!(
            "<safezones.Decision t_s={:.4} s radii_m=[{}] feasible={feasible}>",
            self.0.stop_time_s(),
            radii.join(", ")
        )
    }

    /// The stop's duration t_s [s].
    #[getter]
    fn stop_time_s(&self) -> f64 {
        self.0.stop_time_s()
    }

    /// The zone radii [m].
    #[getter]
    fn radii_m(&self) -> Vec<f64> {
        self.0.radii_m.to_vec()
    }

    /// Whether its search found it feasible (None: no search).
    #[getter]
    fn feasible(&self) -> Option<bool> {
        self.0.feasible
    }
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("Error", m.py().get_type::<Error>())?;
    m.add("Interrupted", m.py().get_type::<Interrupted>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<PyExperiment>()?;
    m.add_class::<Context>()?;
    m.add_class::<PyStop>()?;
    m.add_class::<PyDecision>()?;
    m.add_function(wrap_pyfunction!(load, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(summary, m)?)?;
    m.add_function(wrap_pyfunction!(read_runs, m)?)?;
    m.add_function(wrap_pyfunction!(bundled, m)?)?;
    m.add_function(wrap_pyfunction!(paired, m)?)?;
    m.add_function(wrap_pyfunction!(trace, m)?)?;
    m.add_function(wrap_pyfunction!(register, m)?)?;
    m.add_function(wrap_pyfunction!(strategies, m)?)?;
    Ok(())
}
