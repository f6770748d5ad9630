//! A ROS 2 node on a domain, and typed readers and writers on its topics: the one place
//! vguide-crtk touches `ros2-client`.

use ros2_client::{Context, ContextOptions, Node, NodeName, NodeOptions, Publisher, Subscription};

use crate::config::CrtkConfig;
use crate::error::CrtkError;
use crate::msg::RosMessage;

/// A node and the configuration its topics are named and QoS'd by.
pub struct RosNode {
    node: Node,
    context: Context,
    config: CrtkConfig,
}

impl RosNode {
    /// A node named `name` (e.g. `vguide`) on the configuration's domain.
    pub fn open(config: &CrtkConfig, name: &str) -> Result<Self, CrtkError> {
        let dds = |e: String| CrtkError::Dds {
            what: format!("opening DDS domain {}", config.domain_id()),
            detail: e,
        };
        let context = Context::with_options(ContextOptions::new().domain_id(config.domain_id()))
            .map_err(|e| dds(format!("{e:?}")))?;
        let node_name = NodeName::new("/", name).map_err(|e| dds(format!("{e:?}")))?;
        let node = context
            .new_node(node_name, NodeOptions::new().enable_rosout(false))
            .map_err(|e| dds(format!("{e:?}")))?;
        Ok(Self {
            node,
            context,
            config: config.clone(),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &CrtkConfig {
        &self.config
    }

    /// The DDS context (for discovery).
    pub fn context(&self) -> &Context {
        &self.context
    }

    /// The error for `what` on `<namespace>/<base>`.
    fn dds_error(
        &self,
        what: &str,
        base: &str,
    ) -> impl Fn(ros2_client::CreateError) -> CrtkError + use<> {
        let what = format!("{what} {}/{base}", self.config.namespace());
        move |e| CrtkError::Dds {
            what: what.clone(),
            detail: format!("{e:?}"),
        }
    }

    fn topic<M: RosMessage>(
        &mut self,
        base: &str,
    ) -> Result<ros2_client::dds::rustdds::Topic, CrtkError> {
        let name = self.config.topic(base);
        self.node
            .create_topic(&name, M::type_name(), &self.config.qos())
            .map_err(self.dds_error("creating topic", base))
    }

    /// A reader of `<namespace>/<base>`.
    pub fn reader<M: RosMessage>(&mut self, base: &str) -> Result<Subscription<M>, CrtkError> {
        let topic = self.topic::<M>(base)?;
        let error = self.dds_error("subscribing to", base);
        self.node
            .create_subscription::<M>(&topic, None)
            .map_err(error)
    }

    /// A writer of `<namespace>/<base>`.
    pub fn writer<M: RosMessage>(&mut self, base: &str) -> Result<Publisher<M>, CrtkError> {
        let topic = self.topic::<M>(base)?;
        let error = self.dds_error("publishing", base);
        self.node.create_publisher::<M>(&topic, None).map_err(error)
    }
}
