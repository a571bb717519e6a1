// Folder dataset -> rosbag (dataset_player --to-bag).
#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/Imu.h>
#include <tf2_msgs/TFMessage.h>

#include <cstring>

#include "thin_wire_vo/dataset/dataset.h"

namespace twv {
namespace {

ros::Time toRosTime(double t) {
  // ros::Time rejects negative stamps; relative-clock datasets start at >= 0 anyway.
  return ros::Time(std::max(t, 1e-9));
}

sensor_msgs::CameraInfo toCameraInfo(const CameraModel& c, const std_msgs::Header& h) {
  sensor_msgs::CameraInfo ci;
  ci.header = h;
  ci.width = c.width;
  ci.height = c.height;
  ci.distortion_model = "plumb_bob";
  ci.D = {c.k1, c.k2, c.p1, c.p2, c.k3};
  ci.K = {c.fx, 0, c.cx, 0, c.fy, c.cy, 0, 0, 1};
  ci.R = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  ci.P = {c.fx, 0, c.cx, 0, 0, c.fy, c.cy, 0, 0, 0, 1, 0};
  return ci;
}

}  // namespace

bool writeRosbag(DatasetReader* reader, const std::string& out_bag, const BagWriteOptions& o,
                 BagWriteResult* result, std::string* error) {
  *result = BagWriteResult();
  rosbag::Bag bag;
  try {
    bag.open(out_bag, rosbag::bagmode::Write);
  } catch (const std::exception& e) {
    *error = out_bag + ": cannot create bag: " + e.what();
    return false;
  }
  const std::string cam_frame = o.frame_id.empty() ? reader->imageFrameId() : o.frame_id;
  try {
    reader->rewind();
    bool tf_written = false;
    DatasetEvent ev;
    uint32_t seq = 0, imu_seq = 0;
    while (reader->next(&ev)) {
      const ros::Time stamp = toRosTime(ev.t);
      if (!tf_written && reader->hasTCamImu()) {
        // The camera-IMU extrinsic travels as a static transform (parent camera, child IMU),
        // which is where the node looks for it.
        tf2_msgs::TFMessage tf;
        geometry_msgs::TransformStamped ts;
        ts.header.stamp = stamp;
        ts.header.frame_id = cam_frame;
        ts.child_frame_id = reader->imuFrameId();
        const Eigen::Isometry3d& T = reader->T_cam_imu();
        const Eigen::Quaterniond q(T.linear());
        ts.transform.translation.x = T.translation().x();
        ts.transform.translation.y = T.translation().y();
        ts.transform.translation.z = T.translation().z();
        ts.transform.rotation.x = q.x();
        ts.transform.rotation.y = q.y();
        ts.transform.rotation.z = q.z();
        ts.transform.rotation.w = q.w();
        tf.transforms.push_back(ts);
        bag.write("/tf_static", stamp, tf);
        tf_written = true;
      }
      if (ev.type == EventType::kImu) {
        sensor_msgs::Imu m;
        m.header.stamp = stamp;
        m.header.seq = imu_seq++;
        m.header.frame_id = reader->imuFrameId();
        m.orientation_covariance[0] = -1;  // no orientation estimate
        m.angular_velocity.x = ev.imu.gyro.x();
        m.angular_velocity.y = ev.imu.gyro.y();
        m.angular_velocity.z = ev.imu.gyro.z();
        m.linear_acceleration.x = ev.imu.accel.x();
        m.linear_acceleration.y = ev.imu.accel.y();
        m.linear_acceleration.z = ev.imu.accel.z();
        bag.write(o.imu_topic, stamp, m);
        ++result->imu;
      } else if (ev.type == EventType::kImage) {
        sensor_msgs::Image im;
        im.header.stamp = stamp;
        im.header.seq = seq++;
        im.header.frame_id = cam_frame;
        const cv::Mat& src = (!o.mono && !ev.color.empty()) ? ev.color : ev.gray;
        im.encoding = src.channels() == 3 ? "bgr8" : "mono8";
        im.width = src.cols;
        im.height = src.rows;
        im.step = static_cast<uint32_t>(src.cols * src.elemSize());
        im.is_bigendian = 0;
        im.data.resize(size_t(im.step) * im.height);
        for (int r = 0; r < src.rows; ++r)
          std::memcpy(&im.data[size_t(r) * im.step], src.ptr(r), im.step);
        bag.write(o.image_topic, stamp, im);
        bag.write(o.camera_info_topic, stamp, toCameraInfo(ev.camera, im.header));
        ++result->frames;
        ++result->camera_infos;
        if (o.progress) o.progress(result->frames);
      }
    }
    bag.close();
  } catch (const std::exception& e) {
    *error = out_bag + ": write failed: " + e.what();
    return false;
  }
  if (!reader->error().empty()) {
    *error = reader->error();
    return false;
  }
  if (result->frames == 0) {
    *error = "no readable frame in the input";
    return false;
  }
  return true;
}

}  // namespace twv
